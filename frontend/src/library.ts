/**
 * The gesture library (`GET /api/library`): parsing, filtering and grouping by semantic
 * type. Pure; the DOM side lives in libraryView.ts, the wiring in main.ts.
 */

export type LibrarySource = "authored" | "labanotation" | "bandai" | (string & {});

export interface LibraryUnit {
  /** e.g. "20_FINGERS_THREE"; also the `/api/library/{id}` path segment. */
  readonly id: string;
  /** Semantic type, e.g. "FINGERS_THREE". */
  readonly type: string;
  readonly description: string;
  /** Example sentences the gesture fits. */
  readonly sentences: readonly string[];
  readonly keywords: readonly string[];
  readonly source: LibrarySource;
  readonly licence: string;
  /** Seconds. */
  readonly duration: number;
  readonly frames: number;
  /** True for the left-right mirror of another unit. */
  readonly mirrored: boolean;
}

export interface UnitGroup {
  readonly type: string;
  /** The type for people: "FINGERS_THREE" -> "Fingers three". */
  readonly title: string;
  readonly units: readonly LibraryUnit[];
}

function str(v: unknown, fallback = ""): string {
  return typeof v === "string" ? v : typeof v === "number" ? String(v) : fallback;
}

function num(v: unknown): number {
  return typeof v === "number" && Number.isFinite(v) ? v : 0;
}

function strings(v: unknown): string[] {
  return Array.isArray(v) ? v.filter((x): x is string => typeof x === "string" && x.trim() !== "") : [];
}

/** Keep the well-formed entries of a /api/library answer (an entry needs an id). */
export function parseLibraryList(body: unknown): LibraryUnit[] {
  if (!Array.isArray(body)) throw new TypeError("/api/library did not return a list");
  return body.flatMap((raw: unknown): LibraryUnit[] => {
    if (typeof raw !== "object" || raw === null) return [];
    const r = raw as Record<string, unknown>;
    const id = str(r.id);
    if (!id) return [];
    return [
      {
        id,
        type: str(r.type, "OTHER") || "OTHER",
        description: str(r.description),
        sentences: strings(r.sentences),
        keywords: strings(r.keywords),
        source: str(r.source, "other") || "other",
        licence: str(r.licence),
        duration: num(r.duration),
        frames: num(r.frames),
        mirrored: r.mirrored === true,
      },
    ];
  });
}

/** "FINGERS_THREE" -> "Fingers three", "OK_SIGN" -> "Ok sign". */
export function prettyType(type: string): string {
  const words = type.replace(/[_\s]+/g, " ").trim().toLowerCase();
  return words ? words[0]!.toUpperCase() + words.slice(1) : "Other";
}

/** Everything the filter box searches in one unit, lower case. */
function haystack(u: LibraryUnit): string {
  return [u.id, u.type, prettyType(u.type), u.description, u.source, ...u.keywords, ...u.sentences].join("\n").toLowerCase();
}

const hayCache = new WeakMap<LibraryUnit, string>();

/**
 * Units where every word of `query` (case-insensitive) occurs in the id, type (raw or
 * pretty), description, source, a keyword or an example sentence. Order is kept.
 */
export function filterUnits(units: readonly LibraryUnit[], query: string): LibraryUnit[] {
  const words = query.toLowerCase().split(/\s+/).filter(Boolean);
  if (words.length === 0) return [...units];
  return units.filter((u) => {
    let hay = hayCache.get(u);
    if (hay === undefined) hayCache.set(u, (hay = haystack(u)));
    return words.every((w) => (hay as string).includes(w));
  });
}

const collator = new Intl.Collator(undefined, { numeric: true, sensitivity: "base" });

/** Groups by type, sorted by pretty title; units within a group by id (naturally: 2 before 10). */
export function groupByType(units: readonly LibraryUnit[]): UnitGroup[] {
  const groups = new Map<string, LibraryUnit[]>();
  for (const u of units) {
    const list = groups.get(u.type);
    if (list) list.push(u);
    else groups.set(u.type, [u]);
  }
  return [...groups]
    .map(([type, list]) => ({ type, title: prettyType(type), units: list.sort((a, b) => collator.compare(a.id, b.id)) }))
    .sort((a, b) => collator.compare(a.title, b.title) || collator.compare(a.type, b.type));
}
