/**
 * Streamed takes: play a take while it is being made, from the pieces of motion the server
 * publishes on `/api/takes/{id}/events?pieces=true` (backend `pipeline/stream.py`).
 *
 * Decisions: the take's `<audio>` stays the clock (the viewer shows the pose at
 * `audio.currentTime`, as for a finished take); the motion is one `Motion` whose arrays are
 * allocated for the whole take and filled in place as pieces arrive, and whose `numFrames` is
 * the frames that have arrived, so the player clamps to them and never shows a frame not yet
 * made. A gate with hysteresis pauses the audio when the playhead comes within `LOW_WATER_S`
 * of the last frame that arrived (also after a seek past it) and plays it again once
 * `RESUME_S` are there, with a visible "waiting" note meanwhile: playback never runs ahead of
 * the motion. It also starts so: the first pose as soon as the first piece is in, the speech
 * once `RESUME_S` of motion are. The finished take is then loaded as today (`SpeakPanel.show`), where it was.
 */
import { ApiError } from "./api";
import { parseMotion, type Motion, type Segment, type Word } from "./motionJson";
import { filePlaying } from "./playing";
import { followTake, readStream, type ProgressUpdate } from "./progress";
import { canonicalSkeleton } from "./skeleton";
import { fetchTakeAudio, type Take } from "./takesApi";
import type { Viewer } from "./viewer";

/**
 * Wait when less motion than this is ahead of the playhead (s): enough for the gate, which runs on every
 * animation frame (60 Hz, drawn or not), to pause the audio before the pose would stand still; no more, as
 * every tenth of a second of it is a tenth less for the second piece to arrive in while the first plays.
 */
export const LOW_WATER_S = 0.1;
/** Play again once this much is ahead (or the take is complete) (s). */
export const RESUME_S = 1.5;

/** One `piece` event: frames `start .. start + frames.length` of a take of `total` frames. */
export interface PieceDoc {
  readonly index: number;
  readonly start: number;
  readonly total: number;
  readonly fps: number;
  readonly joints: readonly string[];
  readonly frames: readonly unknown[];
  readonly words: readonly unknown[];
  readonly segments: readonly unknown[];
}

const isInt = (v: unknown): v is number => typeof v === "number" && Number.isInteger(v) && v >= 0;

/** The data of a `piece` event; null when it is not what the API sends. */
export function parsePiece(data: string): PieceDoc | null {
  let doc: unknown;
  try {
    doc = JSON.parse(data);
  } catch {
    return null;
  }
  if (typeof doc !== "object" || doc === null) return null;
  const r = doc as Record<string, unknown>;
  if (!isInt(r.index) || !isInt(r.start) || !isInt(r.total) || typeof r.fps !== "number" || !(r.fps > 0)) return null;
  if (!Array.isArray(r.joints) || !Array.isArray(r.frames) || r.frames.length === 0 || r.start + r.frames.length > r.total) return null;
  return {
    index: r.index, start: r.start, total: r.total, fps: r.fps, joints: r.joints as string[], frames: r.frames,
    words: Array.isArray(r.words) ? r.words : [], segments: Array.isArray(r.segments) ? r.segments : [],
  };
}

/** A take's motion filling up piece by piece; `numFrames` is what has arrived, `duration` the whole take's. */
export class GrowingMotion implements Motion {
  readonly numJoints = canonicalSkeleton.joints.length;
  readonly skeletonName = canonicalSkeleton.name;
  readonly root: Float32Array;
  readonly rotations: Float32Array;
  readonly gamma = null;
  readonly meta: Readonly<Record<string, unknown>> = {};
  words: readonly Word[] = [];
  segments: readonly Segment[] = [];
  /** Frames that have arrived (always a prefix: pieces come in order). */
  arrived = 0;

  constructor(readonly total: number, readonly fps: number) {
    this.root = new Float32Array(total * 3);
    this.rotations = new Float32Array(total * this.numJoints * 4);
  }

  get numFrames(): number {
    return Math.max(1, this.arrived);
  }

  get duration(): number {
    return Math.max(0, this.total - 1) / this.fps;
  }

  get complete(): boolean {
    return this.arrived >= this.total;
  }

  /** Add the next piece (parsed like a motion document, joints by name); false if it is not the next one. */
  add(piece: PieceDoc): boolean {
    if (piece.start !== this.arrived || piece.total !== this.total) return false;
    const part = parseMotion(
      { format: "gesticulate-motion", version: 1, fps: piece.fps, skeleton: this.skeletonName, joints: piece.joints,
        frames: piece.frames, words: piece.words, segments: piece.segments, gamma: null, meta: {} },
      canonicalSkeleton,
    );
    this.root.set(part.root, piece.start * 3);
    this.rotations.set(part.rotations, piece.start * this.numJoints * 4);
    this.arrived = piece.start + part.numFrames;
    this.words = part.words;
    this.segments = part.segments;
    return true;
  }

  /** The finished take's motion fills whatever did not arrive as pieces. */
  fill(finished: Motion): void {
    if (finished.numFrames !== this.total) return;
    this.root.set(finished.root);
    this.rotations.set(finished.rotations);
    this.arrived = this.total;
  }
}

/** Whether playback must wait at `time` with `arrived` of `total` frames (hysteresis on `waiting`). */
export function mustWait(time: number, arrived: number, total: number, fps: number, waiting: boolean): boolean {
  if (arrived >= total) return false;
  const ahead = arrived / fps - time;
  return ahead < (waiting ? RESUME_S : LOW_WATER_S);
}

/** What a streamed take did in the page (also read by the benchmark through `window.__gesticulateStream`). */
export interface StreamStats {
  takeId: string;
  /** performance.now() of: the take accepted (the upload done), the first piece's arrival, playback started, the
   * first animation frame after that (the first gesture on screen), the final event. */
  createdAt: number;
  firstPieceAt: number | null;
  startedAt: number | null;
  firstFrameAt: number | null;
  /** When the speech started playing (once `RESUME_S` of motion had arrived). */
  playingAt: number | null;
  doneAt: number | null;
  pieces: number;
  /** Times playback waited for motion while playing (not counting waits after a seek). */
  stalls: number;
  /** Where each of those waits began: the speech's time and the motion made up to then (s). */
  stallsAt: { time: number; madeTo: number }[];
  /** Waits after a seek past the motion that had arrived. */
  seekWaits: number;
}

declare global {
  interface Window {
    __gesticulateStream?: StreamStats;
  }
}

/** Follows one take's pieces and plays them on the viewer as they come. */
export class TakeStream {
  readonly stats: StreamStats;
  private motion: GrowingMotion | null = null;
  private waiting = false;
  private held = false; // the gate paused the audio (not the person)
  private lastTime = 0;
  private raf = 0;
  private readonly note: HTMLElement;
  private readonly audioReady: Promise<boolean>;

  constructor(
    private readonly take: Take,
    private readonly viewer: Viewer,
    private readonly audio: HTMLAudioElement,
    setAudio: (blob: Blob) => Promise<void>,
  ) {
    this.stats = {
      takeId: take.id, createdAt: performance.now(), firstPieceAt: null, startedAt: null, firstFrameAt: null, playingAt: null, doneAt: null,
      pieces: 0, stalls: 0, stallsAt: [], seekWaits: 0,
    };
    window.__gesticulateStream = this.stats;
    this.note = document.createElement("div");
    this.note.className = "stream-wait";
    this.note.setAttribute("role", "status");
    this.note.hidden = true;
    Object.assign(this.note.style, {
      position: "fixed", left: "50%", top: "4.5rem", transform: "translateX(-50%)", padding: "0.35rem 0.8rem",
      borderRadius: "999px", background: "rgba(20, 24, 32, 0.85)", color: "#fff", font: "500 0.9rem system-ui, sans-serif",
      zIndex: "20", pointerEvents: "none",
    });
    document.body.appendChild(this.note);
    // The speech is saved before the take is accepted: fetch it while the first piece is made.
    this.audioReady = fetchTakeAudio(take.id).then(setAudio).then(() => true, () => false);
  }

  /** Where the stream's playback is (for the finished take to go on from there); null if it never played. */
  position(): { time: number; playing: boolean } | null {
    if (!this.motion || this.stats.startedAt === null) return null;
    return { time: this.audio.currentTime, playing: !this.audio.paused || this.held };
  }

  /** Read the take's events with its pieces until it is done or failed; the final take. */
  async follow(onProgress: (p: ProgressUpdate) => void, fetchFn: typeof fetch = fetch): Promise<Take> {
    try {
      const final = await this.read(onProgress, fetchFn);
      if (final) return final;
    } catch (e) {
      if (e instanceof ApiError) throw e;
    }
    // The stream ended early (a restart, a proxy): follow without pieces, as for any take.
    this.viewer.waitForTake(false);
    return followTake(this.take.id, { onProgress }, undefined, fetchFn);
  }

  /** Stop following: the gate lets go (audio it held plays on when the finished take is shown: `position`). */
  stop(): void {
    cancelAnimationFrame(this.raf);
    this.note.remove();
    this.stats.doneAt = performance.now();
  }

  private read(onProgress: (p: ProgressUpdate) => void, fetchFn: typeof fetch): Promise<Take | null> {
    const onPiece = async (data: string) => {
      const piece = parsePiece(data);
      if (piece) await this.onPiece(piece);
    };
    return readStream(this.take.id, { onProgress, onPiece }, undefined, fetchFn);
  }

  private async onPiece(piece: PieceDoc): Promise<void> {
    if (!this.motion) this.motion = new GrowingMotion(piece.total, piece.fps);
    if (!this.motion.add(piece)) return;
    this.stats.pieces++;
    if (this.stats.firstPieceAt !== null) return;
    this.stats.firstPieceAt = performance.now();
    this.viewer.waitForTake(false);
    if (!(await this.audioReady)) return; // no audio: the finished take is shown as before
    // The first pose at once; the speech once RESUME_S of motion is there (the gate starts it).
    const ready = !mustWait(0, this.motion.arrived, this.motion.total, this.motion.fps, true);
    // Not yet "the take" on the stage (the test hook's takeId, the history's highlight): that is the finished one.
    this.viewer.load(this.motion, filePlaying("json", this.take.filename), this.take.filename, { audio: this.audio, autoplay: ready });
    this.waiting = this.held = !ready;
    this.stats.startedAt = performance.now();
    if (ready) this.stats.playingAt = this.stats.startedAt;
    else this.showWait(0, this.motion);
    this.lastTime = 0;
    this.raf = requestAnimationFrame(() => this.gate());
  }

  private showWait(t: number, m: GrowingMotion): void {
    this.note.textContent = `Waiting for the motion at ${t.toFixed(1)} s (made up to ${(m.arrived / m.fps).toFixed(1)} s)…`;
    this.note.hidden = false;
  }

  /** Once per animation frame: hold the audio while the motion at its time has not arrived. */
  private gate(): void {
    const m = this.motion;
    if (!m) return;
    this.stats.firstFrameAt ??= performance.now();
    const t = this.audio.currentTime;
    const seeked = Math.abs(t - this.lastTime) > 0.5;
    this.lastTime = t;
    const wait = mustWait(t, m.arrived, m.total, m.fps, this.waiting);
    if (wait && !this.waiting) {
      if (!this.audio.paused) {
        this.audio.pause();
        this.held = true;
        if (seeked) this.stats.seekWaits++;
        else {
          this.stats.stalls++;
          this.stats.stallsAt.push({ time: t, madeTo: m.arrived / m.fps });
        }
      } else if (seeked) {
        this.stats.seekWaits++;
      }
      this.showWait(t, m);
    } else if (!wait && this.waiting) {
      this.note.hidden = true;
      if (this.held) this.audio.play().catch(() => undefined);
      this.stats.playingAt ??= performance.now();
      this.held = false;
    }
    this.waiting = wait;
    if (!m.complete || this.waiting) this.raf = requestAnimationFrame(() => this.gate());
  }
}
