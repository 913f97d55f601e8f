/**
 * The take's timeline under the stage: words and retrieved gestures as labelled spans on a
 * time axis, a playhead, click to jump. The maths (scale, lanes, lookup, scrolling) is pure
 * and unit-tested; `Timeline` is the DOM around it.
 */
import type { Segment, Word } from "./motionJson";
import { formatTime } from "./sampleList";

export type SpanKind = "word" | "gesture";

export interface Span {
  readonly kind: SpanKind;
  readonly start: number;
  readonly end: number;
  readonly label: string;
  /** Hover text. */
  readonly title: string;
}

export interface Placed extends Span {
  readonly lane: number;
  /** The label does not fit beside its neighbours and is clipped to the span's width. */
  readonly clipped: boolean;
}

/** Pixels per second: fill the view, but never so dense that words become unreadable. */
export function pxPerSecond(duration: number, viewWidth: number, minPxPerSecond = 90): number {
  if (!(duration > 0)) return minPxPerSecond;
  return Math.max(viewWidth / duration, minPxPerSecond);
}

export const timeToX = (t: number, pps: number): number => t * pps;

/** The time under x (content pixels), clamped to [0, duration]. */
export function xToTime(x: number, pps: number, duration: number): number {
  const t = x / pps;
  return t < 0 || !Number.isFinite(t) ? 0 : t > duration ? duration : t;
}

/** Rough label width in pixels (the timeline's 11-12 px font). */
export const labelWidth = (label: string): number => 10 + label.length * 6.5;

/**
 * Put spans into lanes so labels don't overlap: each span goes into the first lane free at its
 * start, counting the label's width when it is wider than the span. When every lane is taken,
 * it goes into the lane that frees first and its label is clipped to the span.
 */
export function assignLanes(spans: readonly Span[], pps: number, maxLanes: number, gap = 3): Placed[] {
  const order = spans.map((_, i) => i).sort((a, b) => (spans[a] as Span).start - (spans[b] as Span).start || a - b);
  const laneEnd: number[] = [];
  const placed: Placed[] = new Array<Placed>(spans.length);
  for (const i of order) {
    const s = spans[i] as Span;
    const x0 = timeToX(s.start, pps);
    const x1 = timeToX(s.end, pps);
    const full = Math.max(x1, x0 + labelWidth(s.label));
    let lane = laneEnd.findIndex((end) => end + gap <= x0);
    let clipped = false;
    if (lane < 0 && laneEnd.length < maxLanes) lane = laneEnd.length;
    if (lane < 0) {
      lane = laneEnd.indexOf(Math.min(...laneEnd));
      clipped = true;
    }
    laneEnd[lane] = clipped ? Math.max(laneEnd[lane] as number, x1) : full;
    placed[i] = { ...s, lane, clipped };
  }
  return placed;
}

/** Index of the span (sorted by start, not overlapping) that contains t, or -1. */
export function spanAt(spans: readonly Span[], t: number): number {
  let lo = 0;
  let hi = spans.length - 1;
  while (lo <= hi) {
    const mid = (lo + hi) >> 1;
    const s = spans[mid] as Span;
    if (t < s.start) hi = mid - 1;
    else if (t >= s.end) lo = mid + 1;
    else return mid;
  }
  return -1;
}

/**
 * Where to scroll so the playhead stays in view: unchanged while it is inside the middle
 * band of the view, else a page turn that puts it at the band's start.
 */
export function followScroll(playheadX: number, scroll: number, viewWidth: number, contentWidth: number, band: readonly [number, number] = [0.15, 0.8]): number {
  const max = Math.max(0, contentWidth - viewWidth);
  if (playheadX >= scroll + viewWidth * band[0] && playheadX <= scroll + viewWidth * band[1]) return scroll;
  return Math.min(max, Math.max(0, playheadX - viewWidth * band[0]));
}

/** Tick spacing in seconds for a scale: about one labelled tick per 80 px. */
export function tickStep(pps: number): number {
  for (const step of [0.5, 1, 2, 5, 10, 15, 30, 60]) if (step * pps >= 80) return step;
  return 120;
}

/** The take's words and gesture segments as spans. */
export function takeSpans(words: readonly Word[], segments: readonly Segment[]): Span[] {
  const w = words.filter((x) => x.end > x.start).map((x): Span => ({ kind: "word", start: x.start, end: x.end, label: x.word, title: `${x.word} · ${formatTime(x.start)}` }));
  const g = segments
    .filter((s) => s.end > s.start)
    .map((s): Span => {
      const label = s.type ? s.type.toLowerCase().replace(/_/g, " ") : s.unit;
      const extra = [s.unit, s.word ? `“${s.word}”` : "", s.score !== undefined ? `score ${s.score.toFixed(2)}` : ""].filter(Boolean).join(" · ");
      return { kind: "gesture", start: s.start, end: s.end, label, title: `${label} · ${extra}` };
    });
  return [...w.sort((a, b) => a.start - b.start), ...g.sort((a, b) => a.start - b.start)];
}

// ---- DOM -------------------------------------------------------------------------------

const LANES: Readonly<Record<SpanKind, number>> = { word: 2, gesture: 2 };

export class Timeline {
  private readonly scroller: HTMLDivElement;
  private readonly content: HTMLDivElement;
  private readonly playhead: HTMLDivElement;
  private spans: Span[] = [];
  private words: Span[] = [];
  private wordButtons: HTMLElement[] = [];
  private duration = 0;
  private pps = 90;
  private activeWord = -1;
  private userScrollUntil = 0;
  /** Called with the time the user clicked. */
  onSeek: ((time: number) => void) | null = null;

  constructor(private readonly root: HTMLElement) {
    this.scroller = document.createElement("div");
    this.scroller.className = "tl-scroll";
    this.content = document.createElement("div");
    this.content.className = "tl-content";
    this.playhead = document.createElement("div");
    this.playhead.className = "tl-playhead";
    this.scroller.appendChild(this.content);
    root.replaceChildren(this.scroller);
    this.content.addEventListener("click", (ev) => {
      const span = (ev.target as HTMLElement).closest<HTMLElement>(".tl-span");
      const t = span ? Number(span.dataset.start) : xToTime(ev.clientX - this.content.getBoundingClientRect().left, this.pps, this.duration);
      this.onSeek?.(t);
    });
    // A wheel or drag on the timeline holds auto-follow off for a while.
    const hold = () => (this.userScrollUntil = performance.now() + 4000);
    this.scroller.addEventListener("wheel", hold, { passive: true });
    this.scroller.addEventListener("pointerdown", hold);
    new ResizeObserver(() => this.layout()).observe(root);
  }

  /** Show a take's spans (empty lists hide the timeline). */
  set(duration: number, spans: Span[]): void {
    this.duration = duration;
    this.spans = spans;
    this.words = spans.filter((s) => s.kind === "word");
    this.root.hidden = spans.length === 0 && duration <= 0;
    this.layout();
  }

  clear(): void {
    this.set(0, []);
  }

  private layout(): void {
    if (this.root.hidden) return;
    const view = this.scroller.clientWidth || this.root.clientWidth || 600;
    this.pps = pxPerSecond(this.duration, view);
    const width = Math.ceil(timeToX(this.duration, this.pps));
    this.content.style.width = `${width}px`;
    const frag = document.createDocumentFragment();
    const step = tickStep(this.pps);
    const ruler = document.createElement("div");
    ruler.className = "tl-ruler";
    for (let t = 0; t <= this.duration + 1e-9; t += step) {
      const tick = document.createElement("span");
      tick.className = "tl-tick";
      tick.style.left = `${timeToX(t, this.pps)}px`;
      tick.textContent = formatTime(t).replace(/\.0$/, "");
      ruler.appendChild(tick);
    }
    frag.appendChild(ruler);
    this.wordButtons = [];
    for (const kind of ["word", "gesture"] as const) {
      const track = document.createElement("div");
      track.className = `tl-track ${kind}s`;
      track.dataset.label = kind === "word" ? "Words" : "Gestures";
      const list = this.spans.filter((s) => s.kind === kind);
      const placed = assignLanes(list, this.pps, LANES[kind]);
      track.style.setProperty("--lanes", String(Math.max(1, ...placed.map((p) => p.lane + 1))));
      for (const p of placed) {
        const b = document.createElement("button");
        b.type = "button";
        b.className = `tl-span ${kind}${p.clipped ? " clipped" : ""}`;
        b.style.left = `${timeToX(p.start, this.pps)}px`;
        b.style.width = `${Math.max(2, timeToX(p.end - p.start, this.pps))}px`;
        b.style.setProperty("--lane", String(p.lane));
        b.dataset.start = String(p.start);
        b.dataset.end = String(p.end);
        b.textContent = p.label;
        b.title = p.title;
        track.appendChild(b);
        if (kind === "word") this.wordButtons.push(b);
      }
      frag.appendChild(track);
    }
    frag.appendChild(this.playhead);
    this.content.replaceChildren(frag);
    this.activeWord = -1;
  }

  /** Move the playhead (every animation frame); follows it while playing. */
  update(time: number, playing: boolean): void {
    if (this.root.hidden) return;
    const x = timeToX(Math.min(Math.max(time, 0), this.duration), this.pps);
    this.playhead.style.transform = `translateX(${x}px)`;
    const w = spanAt(this.words, time);
    if (w !== this.activeWord) {
      this.wordButtons[this.activeWord]?.classList.remove("current");
      this.wordButtons[w]?.classList.add("current");
      this.activeWord = w;
    }
    if (playing && performance.now() > this.userScrollUntil) {
      const next = followScroll(x, this.scroller.scrollLeft, this.scroller.clientWidth, this.content.offsetWidth);
      if (next !== this.scroller.scrollLeft) this.scroller.scrollLeft = next;
    }
  }
}
