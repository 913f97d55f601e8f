/**
 * Playback: a clock over a Motion, and pose sampling at any time.
 *
 * Why direct pose sampling instead of THREE.AnimationMixer: the motion already arrives as
 * dense per-frame quaternions on a fixed skeleton, so sampling is a two-frame slerp per
 * joint into a reusable buffer. Building an AnimationClip would copy the data into 53
 * tracks and hide the frame maths behind the mixer's own clock, while seek, frame
 * stepping, the test hook and the audio clock (clock.ts) all want "pose at time t" and
 * "which frame is this" to be explicit, pure and unit-testable. (The BVH fixture test
 * does use an AnimationMixer: there the clip comes from three's BVHLoader.)
 */
import type { Motion } from "./motionJson";

export interface FrameBlend {
  /** Frame at or before the time. */
  readonly i0: number;
  /** Frame after it (equal to i0 at the ends). */
  readonly i1: number;
  /** Weight of i1, in [0, 1). */
  readonly alpha: number;
}

/** Clamp a time to the motion's span [0, (numFrames - 1) / fps]. */
export function clampTime(time: number, fps: number, numFrames: number): number {
  const end = Math.max(0, numFrames - 1) / fps;
  if (!(time > 0)) return 0;
  return time > end ? end : time;
}

/** The two frames around `time` (frame i is at i / fps) and the blend weight between them. */
export function frameBlend(time: number, fps: number, numFrames: number): FrameBlend {
  if (numFrames <= 1) return { i0: 0, i1: 0, alpha: 0 };
  const f = clampTime(time, fps, numFrames) * fps;
  // Snap times within float noise of a frame onto it, so frame / fps maps back to frame.
  const nearest = Math.round(f);
  const pos = Math.abs(f - nearest) < 1e-6 ? nearest : f;
  const i0 = Math.min(Math.floor(pos), numFrames - 1);
  const i1 = Math.min(i0 + 1, numFrames - 1);
  return { i0, i1, alpha: i1 === i0 ? 0 : pos - i0 };
}

/** The frame shown at `time`: the last frame whose time is <= `time`. */
export function frameIndex(time: number, fps: number, numFrames: number): number {
  return frameBlend(time, fps, numFrames).i0;
}

/** Wrap (loop) or clamp a time that ran past either end. */
export function advanceTime(time: number, dt: number, duration: number, loop: boolean): { time: number; ended: boolean } {
  const t = time + dt;
  if (duration <= 0) return { time: 0, ended: !loop };
  if (t >= 0 && t <= duration) return { time: t, ended: false };
  if (loop) return { time: ((t % duration) + duration) % duration, ended: false };
  return { time: t < 0 ? 0 : duration, ended: true };
}

/**
 * Spherical interpolation of unit quaternions stored flat (xyzw) at `ao` in `a` and `bo` in `b`,
 * written at `oo` in `out`; takes the shorter arc.
 */
export function slerpFlat(out: Float32Array, oo: number, a: Float32Array, ao: number, b: Float32Array, bo: number, t: number): void {
  const ax = a[ao] as number, ay = a[ao + 1] as number, az = a[ao + 2] as number, aw = a[ao + 3] as number;
  let bx = b[bo] as number, by = b[bo + 1] as number, bz = b[bo + 2] as number, bw = b[bo + 3] as number;
  if (t <= 0) {
    out[oo] = ax; out[oo + 1] = ay; out[oo + 2] = az; out[oo + 3] = aw;
    return;
  }
  let cos = ax * bx + ay * by + az * bz + aw * bw;
  if (cos < 0) {
    cos = -cos; bx = -bx; by = -by; bz = -bz; bw = -bw;
  }
  let wa: number, wb: number;
  if (cos > 0.9995) {
    // Nearly parallel: normalised lerp is accurate and avoids dividing by sin ~ 0.
    wa = 1 - t;
    wb = t;
  } else {
    const theta = Math.acos(cos);
    const sin = Math.sin(theta);
    wa = Math.sin((1 - t) * theta) / sin;
    wb = Math.sin(t * theta) / sin;
  }
  const x = ax * wa + bx * wb, y = ay * wa + by * wb, z = az * wa + bz * wb, w = aw * wa + bw * wb;
  const n = 1 / Math.hypot(x, y, z, w);
  out[oo] = x * n; out[oo + 1] = y * n; out[oo + 2] = z * n; out[oo + 3] = w * n;
}

/** Write the pose at `time` into `root` (3) and `quats` (numJoints * 4): lerp root, slerp joints. */
export function samplePose(motion: Motion, time: number, root: Float32Array, quats: Float32Array): FrameBlend {
  const blend = frameBlend(time, motion.fps, motion.numFrames);
  const { i0, i1, alpha } = blend;
  const r = motion.root;
  for (let k = 0; k < 3; k++) {
    const a = r[i0 * 3 + k] as number;
    root[k] = a + ((r[i1 * 3 + k] as number) - a) * alpha;
  }
  const J = motion.numJoints;
  const rot = motion.rotations;
  for (let j = 0; j < J; j++) {
    slerpFlat(quats, j * 4, rot, (i0 * J + j) * 4, rot, (i1 * J + j) * 4, alpha);
  }
  return blend;
}

export interface PoseTarget {
  setPose(root: ArrayLike<number>, quats: ArrayLike<number>): void;
}

export interface PlayerState {
  readonly time: number;
  readonly frame: number;
  readonly playing: boolean;
  readonly numFrames: number;
  readonly duration: number;
  readonly speed: number;
}

/** Play / pause / seek / step over one Motion, posing a target on every change. */
export class Player {
  private motion: Motion | null = null;
  private root = new Float32Array(3);
  private quats = new Float32Array(0);
  private _time = 0;
  private _playing = false;
  speed = 1;
  loop = true;
  /** Called after every change of time, motion or play state. */
  onChange: (() => void) | null = null;

  constructor(private readonly target: PoseTarget) {}

  get current(): Motion | null {
    return this.motion;
  }

  load(motion: Motion, autoplay = true): void {
    this.motion = motion;
    this.quats = new Float32Array(motion.numJoints * 4);
    this._time = 0;
    this._playing = autoplay && motion.numFrames > 1;
    this.apply();
  }

  /** Forget the motion (the pose stays where it is). */
  unload(): void {
    this.motion = null;
    this._time = 0;
    this._playing = false;
    this.onChange?.();
  }

  get state(): PlayerState {
    const m = this.motion;
    return {
      time: this._time,
      frame: m ? frameIndex(this._time, m.fps, m.numFrames) : 0,
      playing: this._playing,
      numFrames: m?.numFrames ?? 0,
      duration: m?.duration ?? 0,
      speed: this.speed,
    };
  }

  play(): void {
    if (!this.motion || this.motion.numFrames < 2) return;
    if (!this.loop && this._time >= this.motion.duration) this._time = 0;
    this._playing = true;
    this.onChange?.();
  }

  pause(): void {
    this._playing = false;
    this.onChange?.();
  }

  toggle(): void {
    if (this._playing) this.pause();
    else this.play();
  }

  seek(time: number): void {
    if (!this.motion) return;
    this._time = clampTime(time, this.motion.fps, this.motion.numFrames);
    this.apply();
  }

  /** Pause and move by whole frames. */
  step(frames: number): void {
    const m = this.motion;
    if (!m) return;
    this._playing = false;
    const f = Math.min(Math.max(frameIndex(this._time, m.fps, m.numFrames) + frames, 0), m.numFrames - 1);
    this._time = f / m.fps;
    this.apply();
  }

  /**
   * Show the pose at an outside clock's time (the audio element's, for a take): the player's
   * time becomes exactly `time`, so what is on screen and the clock can't drift apart.
   */
  showAt(time: number, playing: boolean): void {
    const m = this.motion;
    if (!m) return;
    const changed = time !== this._time || playing !== this._playing;
    this._time = Math.max(0, time);
    this._playing = playing;
    if (changed) this.apply();
  }

  /** Advance the clock by `dt` wall-clock seconds (call once per animation frame). */
  tick(dt: number): void {
    const m = this.motion;
    if (!m || !this._playing || dt <= 0) return;
    const next = advanceTime(this._time, dt * this.speed, m.duration, this.loop);
    this._time = next.time;
    if (next.ended) this._playing = false;
    this.apply();
  }

  private apply(): void {
    if (this.motion) {
      samplePose(this.motion, this._time, this.root, this.quats); // samplePose clamps to the clip
      this.target.setPose(this.root, this.quats);
    }
    this.onChange?.();
  }
}
