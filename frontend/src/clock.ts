/**
 * Which clock drives playback. A silent clip (sample, library unit, BVH) runs on the player's
 * own wall-clock ticks; a take runs on its audio element: every animation frame shows the pose
 * at `audio.currentTime`, never at a separately kept time, so speech and motion can't drift.
 */
import type { Player } from "./player";

/** What the transport needs of an HTMLMediaElement (the real one in the app). */
export interface MediaClock {
  currentTime: number;
  playbackRate: number;
  loop: boolean;
  readonly paused: boolean;
  readonly duration: number;
  play(): Promise<void>;
  pause(): void;
}

/** The time `frames` motion frames away from the frame shown at `time`, clamped to [0, end]. */
export function stepTime(time: number, frames: number, fps: number, end: number): number {
  const f = Math.floor(time * fps + 1e-6) + frames;
  return Math.min(Math.max(f / fps, 0), Math.max(0, end));
}

export class Transport {
  private media: MediaClock | null = null;
  private _speed = 1;
  private _loop = true;
  /**
   * The frame time a step asked for: the media clock lands on its own sample grid (1/16000 s
   * for a take), a hair before or after it, and a hair before would show the previous frame.
   */
  private held: number | null = null;
  /** Called when play() was refused (autoplay policy, no audio device). */
  onPlayError: ((e: unknown) => void) | null = null;

  constructor(private readonly player: Player) {}

  /** The audio element that clocks the current motion, or null for the player's own clock. */
  get audio(): MediaClock | null {
    return this.media;
  }

  /** Clock the player by `media` (a take) or by itself (null). */
  attach(media: MediaClock | null): void {
    if (this.media && this.media !== media) this.media.pause();
    this.media = media;
    if (media) {
      media.playbackRate = this._speed;
      media.loop = this._loop;
    }
  }

  get speed(): number {
    return this._speed;
  }

  set speed(v: number) {
    this._speed = v;
    this.player.speed = v;
    if (this.media) this.media.playbackRate = v;
  }

  get loop(): boolean {
    return this._loop;
  }

  set loop(v: boolean) {
    this._loop = v;
    this.player.loop = v;
    if (this.media) this.media.loop = v;
  }

  get playing(): boolean {
    return this.media ? !this.media.paused : this.player.state.playing;
  }

  play(): void {
    if (!this.media) return this.player.play();
    this.held = null;
    this.media.play().catch((e: unknown) => this.onPlayError?.(e));
    this.sync();
  }

  pause(): void {
    if (!this.media) return this.player.pause();
    this.media.pause();
    this.sync();
  }

  toggle(): void {
    if (this.playing) this.pause();
    else this.play();
  }

  seek(time: number): void {
    if (!this.media) return this.player.seek(time);
    this.held = null;
    this.media.currentTime = Math.max(0, time);
    this.sync();
  }

  /** Pause and move by whole motion frames. */
  step(frames: number): void {
    if (!this.media) return this.player.step(frames);
    const m = this.player.current;
    if (!m) return;
    this.media.pause();
    const t = stepTime(this.held ?? this.media.currentTime, frames, m.fps, m.duration);
    this.media.currentTime = t;
    this.held = t;
    this.sync();
  }

  /** Once per animation frame, before rendering: pose the body for this frame. */
  tick(dt: number): void {
    if (this.media) this.sync();
    else this.player.tick(dt);
  }

  private sync(): void {
    const media = this.media;
    if (!media) return;
    const now = media.currentTime;
    if (this.held !== null && (!media.paused || Math.abs(now - this.held) > 0.002)) this.held = null;
    this.player.showAt(this.held ?? now, !media.paused);
  }
}
