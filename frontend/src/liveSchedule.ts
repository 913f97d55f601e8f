/**
 * Live mode's timing, pure: when each session sample was captured, which frame is due on
 * screen now, and which arriving frames are already too late.
 *
 * Decisions. The capture clock maps session sample n to the page's clock (performance.now(),
 * ms) as `offset + n / rate`, with `offset` the smallest `arrival - end / rate` over the blocks
 * of the last few seconds: a block reaches the page at the earliest when its last sample was
 * captured, and only later when the main thread is busy, so the minimum is the least-delayed
 * stamp and main-thread jitter never makes the character move early or jerk; the window follows
 * the audio clock's drift. Frame k is due `delay` seconds after the capture of its sample
 * (k / fps s); the pose shown is frame k blended towards k + 1 when that is there. A frame that
 * arrives once its slot is over (k + 1 <= due) is skipped, never queued: the character never
 * falls further behind the voice than the delay; while nothing newer has come it holds the
 * newest frame it had.
 */

export class CaptureClock {
  private readonly anchors: { at: number; offset: number }[] = [];
  private _offset: number | null = null;

  constructor(
    readonly rate: number,
    /** How far back (ms) the least-delayed block is looked for. */
    readonly windowMs = 5000,
  ) {}

  /** A block ending at session sample `end` (exclusive) reached the page at `at` (ms). */
  add(end: number, at: number): void {
    this.anchors.push({ at, offset: at - (end * 1000) / this.rate });
    while (this.anchors.length > 1 && (this.anchors[0] as { at: number }).at < at - this.windowMs) this.anchors.shift();
    let min = Infinity;
    for (const a of this.anchors) min = Math.min(min, a.offset);
    this._offset = min;
  }

  /** Whether a block has come (before that, nothing can be placed in time). */
  get started(): boolean {
    return this._offset !== null;
  }

  /** The page time (ms) at which session sample `n` was captured. */
  captureTime(n: number): number {
    return (this._offset ?? 0) + (n * 1000) / this.rate;
  }

  /** The session time (s) of the sample captured at page time `at` (ms). */
  sessionTime(at: number): number {
    return (at - (this._offset ?? at)) / 1000;
  }
}

/** The frame (fractional) due on screen at page time `at` with the character `delay` s behind. */
export function dueFrame(clock: CaptureClock, at: number, delay: number, fps: number): number {
  return (clock.sessionTime(at) - delay) * fps;
}

/** Frame `k` arrived when frame `due` was on screen: its slot is over, skip it. */
export function isLate(k: number, due: number): boolean {
  return k + 1 <= due;
}

export interface Pick {
  /** The session frame shown. */
  readonly frame: number;
  /** The frame it is blended towards (= frame when none). */
  readonly next: number;
  /** Weight of `next`, [0, 1). */
  readonly alpha: number;
  /** No frame for the due time: the newest earlier one is held. */
  readonly held: boolean;
}

/**
 * What to show when frame `due` (fractional) is due, given which frames are here (`has`):
 * frame floor(due) blended towards the next, else the newest earlier frame not below `oldest`
 * (held), else null (nothing yet).
 */
export function pickFrame(due: number, has: (k: number) => boolean, oldest: number): Pick | null {
  if (!Number.isFinite(due) || due < 0) return null;
  const k = Math.floor(due);
  if (has(k)) {
    const next = has(k + 1) ? k + 1 : k;
    return { frame: k, next, alpha: next > k ? due - k : 0, held: false };
  }
  for (let j = k - 1; j >= Math.max(0, oldest); j--) if (has(j)) return { frame: j, next: j, alpha: 0, held: true };
  return null;
}
