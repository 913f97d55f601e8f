/**
 * What is on the stage, as a discriminated union: each view asks "is it mine?" by `kind`,
 * never by parsing an id string. `playingLabel` is the one place that spells it as text
 * (the test hook's `sampleId`).
 */

export type Playing =
  | { readonly kind: "sample"; readonly id: string }
  | { readonly kind: "library"; readonly unitId: string }
  | { readonly kind: "take"; readonly takeId: string }
  | { readonly kind: "file"; readonly format: "bvh" | "json"; readonly name: string };

export const samplePlaying = (id: string): Playing => ({ kind: "sample", id });
export const unitPlaying = (unitId: string): Playing => ({ kind: "library", unitId });
export const takePlaying = (takeId: string): Playing => ({ kind: "take", takeId });
export const filePlaying = (format: "bvh" | "json", name: string): Playing => ({ kind: "file", format, name });

/** `"take:<id>"`, `"library:<unit>"`, `"bvh:<file>"`, `"file:<name>"`, a sample id; null at rest. */
export function playingLabel(p: Playing | null): string | null {
  if (!p) return null;
  switch (p.kind) {
    case "sample":
      return p.id;
    case "library":
      return `library:${p.unitId}`;
    case "take":
      return `take:${p.takeId}`;
    case "file":
      return `${p.format === "bvh" ? "bvh" : "file"}:${p.name}`;
  }
}

export function samePlaying(a: Playing | null, b: Playing | null): boolean {
  // A sample id may contain a ':' (and so read like another kind's label): compare kinds too.
  return a?.kind === b?.kind && playingLabel(a) === playingLabel(b);
}

/** The id of what plays when it is of kind `kind` (sample id, unit id, take id), else null. */
export function playingSample(p: Playing | null): string | null {
  return p?.kind === "sample" ? p.id : null;
}
export function playingUnit(p: Playing | null): string | null {
  return p?.kind === "library" ? p.unitId : null;
}
export function playingTake(p: Playing | null): string | null {
  return p?.kind === "take" ? p.takeId : null;
}
