/**
 * Live mode on the stage: the frames the server sends, shown a fixed delay behind the voice.
 *
 * Decisions: the frames live in a ring (`LiveMotion`, a few seconds long, so an hour-long session
 * uses the memory of a short one) that is also the `Motion` the viewer's player samples; and the
 * `LivePlayer` is the transport's clock (`MediaClock`, like a take's `<audio>`): every animation
 * frame its `currentTime` is the ring time of the pose `pickFrame` chose for now (liveSchedule.ts),
 * so the viewer, the mannequin, a GLB character and the render loop work unchanged. Seeking and
 * pausing do nothing: live is live. The ring has one slot more than it holds, a copy of slot 0,
 * so the last slot blends into the first.
 */
import { parseMotion, type Motion, type Segment, type Word } from "./motionJson";
import { canonicalSkeleton } from "./skeleton";
import { CaptureClock, dueFrame, isLate, pickFrame, type Pick } from "./liveSchedule";
import type { MediaClock } from "./clock";
import type { LiveFrameStats } from "./liveReport";

/** Seconds of frames the ring holds beyond the delay (what may arrive early). */
const RING_SLACK_S = 8;
/** The most frames whose first time on screen is logged (an hour at 30 fps; then logging stops). */
const LOG_MAX_FRAMES = 108_000;

/** A ring of live frames, readable as a Motion of `capacity + 1` frames. */
export class LiveMotion implements Motion {
  readonly numJoints = canonicalSkeleton.joints.length;
  readonly skeletonName = canonicalSkeleton.name;
  readonly numFrames: number;
  readonly root: Float32Array;
  readonly rotations: Float32Array;
  readonly gamma = null;
  readonly meta: Readonly<Record<string, unknown>> = {};
  words: readonly Word[] = [];
  segments: readonly Segment[] = [];
  /** The session frame in each slot, -1 when empty. */
  private readonly held: Int32Array;

  constructor(
    readonly fps: number,
    readonly capacity: number,
  ) {
    this.numFrames = capacity + 1;
    this.root = new Float32Array(this.numFrames * 3);
    this.rotations = new Float32Array(this.numFrames * this.numJoints * 4);
    this.held = new Int32Array(capacity).fill(-1);
  }

  get duration(): number {
    return this.capacity / this.fps;
  }

  has(k: number): boolean {
    return k >= 0 && this.held[k % this.capacity] === k;
  }

  /** Store session frame `k` from frame `i` of `m` (a parsed motion on the same skeleton). */
  put(k: number, m: Motion, i: number): void {
    const slot = k % this.capacity;
    this.held[slot] = k;
    const J = this.numJoints;
    const root = m.root.subarray(i * 3, i * 3 + 3);
    const rot = m.rotations.subarray(i * J * 4, (i + 1) * J * 4);
    this.root.set(root, slot * 3);
    this.rotations.set(rot, slot * J * 4);
    if (slot === 0) {
      this.root.set(root, this.capacity * 3);
      this.rotations.set(rot, this.capacity * J * 4);
    }
  }

  /** The motion time at which the player shows `pick`. */
  timeOf(pick: Pick): number {
    return ((pick.frame % this.capacity) + pick.alpha) / this.fps;
  }
}

export interface LiveFormat {
  readonly fps: number;
  readonly joints: readonly string[];
  readonly delaySeconds: number;
}

export class LivePlayer implements MediaClock {
  readonly motion: LiveMotion;
  readonly stats: LiveFrameStats = { received: 0, late: 0, early: 0, shown: -1, heldRenders: 0, firstShownAt: [], messageSlackMs: [] };
  playbackRate = 1;
  loop = false;
  readonly paused = false;
  readonly duration = Infinity;
  private last: Pick | null = null;
  /** The due frame never goes back (the capture clock's offset may move by a few ms). */
  private lastDue = -Infinity;

  constructor(
    readonly format: LiveFormat,
    private readonly clock: CaptureClock,
    private readonly now: () => number = () => performance.now(),
  ) {
    this.motion = new LiveMotion(format.fps, Math.ceil((format.delaySeconds + RING_SLACK_S) * format.fps));
  }

  /** The frame (fractional) due now; -Infinity before the capture clock started. */
  due(at = this.now()): number {
    if (!this.clock.started) return -Infinity;
    this.lastDue = Math.max(this.lastDue, dueFrame(this.clock, at, this.format.delaySeconds, this.format.fps));
    return this.lastDue;
  }

  /** A `frames` message: frames `start..` in the motion JSON layout with the session's joints. */
  add(start: number, frames: readonly unknown[]): void {
    if (frames.length === 0) return;
    const m = parseMotion(
      { format: "gesticulate-motion", version: 1, fps: this.format.fps, skeleton: canonicalSkeleton.name, joints: this.format.joints, frames, gamma: null, meta: {} },
      canonicalSkeleton,
    );
    const due = this.due();
    const shown = Math.max(0, Math.floor(due));
    if (this.stats.messageSlackMs.length < LOG_MAX_FRAMES) this.stats.messageSlackMs.push(((start - due) * 1000) / this.format.fps);
    for (let i = 0; i < m.numFrames; i++) {
      const k = start + i;
      this.stats.received++;
      if (isLate(k, due)) this.stats.late++;
      else if (k >= shown + this.motion.capacity) this.stats.early++;
      else this.motion.put(k, m, i);
    }
  }

  /** What to show now; null before the first frame is due. */
  pick(at = this.now()): Pick | null {
    const shown = this.stats.shown;
    return pickFrame(this.due(at), (k) => this.motion.has(k), Math.max(shown, Math.floor(this.lastDue) - this.motion.capacity + 1));
  }

  /** The transport reads this every animation frame: the ring time of the pose due now. */
  get currentTime(): number {
    this.last = this.pick();
    return this.last ? this.motion.timeOf(this.last) : this.stats.shown >= 0 ? this.motion.timeOf({ frame: this.stats.shown, next: this.stats.shown, alpha: 0, held: true }) : 0;
  }

  set currentTime(_: number) {
    // Seeking live motion means nothing.
  }

  play(): Promise<void> {
    return Promise.resolve();
  }

  pause(): void {
    // Live does not pause: the voice goes on.
  }

  /** After the viewer drew a frame at `at`: log the frame that was on it. */
  rendered(at = this.now()): void {
    const p = this.last;
    if (!p) return;
    if (p.held) this.stats.heldRenders++;
    const log = this.stats.firstShownAt;
    for (let k = log.length; k <= p.frame && k < LOG_MAX_FRAMES; k++) log.push(at);
    this.stats.shown = Math.max(this.stats.shown, p.frame);
  }
}
