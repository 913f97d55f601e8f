/** Filtering and grouping of the sample list (pure; the DOM side lives in main.ts). */
import type { SampleInfo } from "./api";

export interface SampleGroup {
  readonly source: string;
  readonly samples: readonly SampleInfo[];
}

/** Samples whose id, name, style or source contain every word of `query` (case-insensitive). */
export function filterSamples(samples: readonly SampleInfo[], query: string): SampleInfo[] {
  const words = query.toLowerCase().split(/\s+/).filter(Boolean);
  if (words.length === 0) return [...samples];
  return samples.filter((s) => {
    const hay = `${s.id} ${s.name} ${s.style} ${s.source}`.toLowerCase();
    return words.every((w) => hay.includes(w));
  });
}

/** Group by source, sources in first-seen order; within a group by name, then style, then id. */
export function groupBySource(samples: readonly SampleInfo[]): SampleGroup[] {
  const groups = new Map<string, SampleInfo[]>();
  for (const s of samples) {
    const list = groups.get(s.source);
    if (list) list.push(s);
    else groups.set(s.source, [s]);
  }
  const collator = new Intl.Collator(undefined, { numeric: true });
  const byName = (a: SampleInfo, b: SampleInfo) =>
    collator.compare(a.name, b.name) || collator.compare(a.style, b.style) || collator.compare(a.id, b.id);
  return [...groups].map(([source, list]) => ({ source, samples: list.sort(byName) }));
}

/** "m:ss.t" for the time display. */
export function formatTime(seconds: number): string {
  const tenths = Math.round(Math.max(0, seconds) * 10);
  const m = Math.floor(tenths / 600);
  const rest = (tenths % 600) / 10;
  return `${m}:${rest < 10 ? "0" : ""}${rest.toFixed(1)}`;
}
