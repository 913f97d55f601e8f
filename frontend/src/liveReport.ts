/**
 * The shapes live mode reports (the status, the test hook's `live()`), types only: the e2e
 * specs import them without the page's modules.
 */

export type LiveState = "connecting" | "live" | "stopping" | "saved" | "ended" | "failed";

/** What the page did with the frames (livePlayer.ts). */
export interface LiveFrameStats {
  /** Frames that came. */
  received: number;
  /** Frames skipped: they came after their slot on screen was over. */
  late: number;
  /** Frames that came further ahead than the ring holds (dropped). */
  early: number;
  /** The session frame on screen (-1 before the first). */
  shown: number;
  /** Animation frames that held an older frame because the due one had not come. */
  heldRenders: number;
  /** performance.now() when session frame k was first on screen (or a later one instead, when k was skipped). */
  firstShownAt: number[];
  /** For each `frames` message as the page read it: how long before its first frame was due (ms; < 0: already due). */
  messageSlackMs: number[];
}

/** The live session as `window.__gesticulate.live()` gives it (livePanel.ts). */
export interface LiveReport {
  readonly state: LiveState;
  readonly session: string | null;
  readonly fps: number | null;
  readonly delaySeconds: number | null;
  readonly maxSeconds: number | null;
  readonly takeId: string | null;
  /** The status line's text. */
  readonly text: string;
  readonly samplesSent: number;
  readonly badMessages: number;
  readonly words: readonly string[];
  /** Loudness (RMS, [0, 1]) per `envelopeBlock` session samples and the page time (ms) each was captured. */
  readonly envelopeBlock: number;
  readonly envelope: readonly number[];
  readonly envelopeAt: readonly number[];
  readonly frames: LiveFrameStats | null;
  /** The microphone's input latency (capture to delivery, ms), the part of the delay before the page's stamps; null where unknown. */
  readonly inputLatencyMs: number | null;
  /** performance.now() of the start, `ready`, and now. */
  readonly startedAt: number;
  readonly readyAt: number | null;
  readonly now: number;
}
