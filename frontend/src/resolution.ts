/**
 * Dynamic resolution: on a renderer that is bound by fill rate (software WebGL), lower the
 * pixel ratio until frames come often enough, and raise it again when there is room. Frame
 * rate matters more than sharpness here: the pose follows the audio clock only as often as
 * a frame is drawn.
 */

export interface GovernorOptions {
  readonly min: number;
  readonly max: number;
  /** Frames per second to reach (default 40: a 30 fps motion then never skips a frame). */
  readonly target?: number;
  /** Above this rate, sharpen again (default 1.6 x target). */
  readonly headroom?: number;
  /** Length of a measuring window, ms. */
  readonly windowMs?: number;
}

export class ResolutionGovernor {
  private ratio: number;
  private windowStart: number | null = null;
  private frames = 0;
  private skip = 1;
  private readonly target: number;
  private readonly headroom: number;
  private readonly windowMs: number;

  constructor(private readonly opts: GovernorOptions) {
    this.ratio = opts.max;
    this.target = opts.target ?? 40;
    this.headroom = opts.headroom ?? this.target * 1.6;
    this.windowMs = opts.windowMs ?? 500;
  }

  get current(): number {
    return this.ratio;
  }

  /** Count a frame at `now` (ms); returns the new pixel ratio when it should change, else null. */
  frame(now: number): number | null {
    if (this.windowStart === null) {
      this.windowStart = now;
      return null;
    }
    this.frames++;
    const elapsed = now - this.windowStart;
    if (elapsed < this.windowMs) return null;
    const fps = (this.frames * 1000) / elapsed;
    this.windowStart = now;
    this.frames = 0;
    // The window after a change pays for the resize: don't judge by it.
    if (this.skip > 0) {
      this.skip--;
      return null;
    }
    let next = this.ratio;
    // Cost goes with the pixel count, i.e. the ratio squared.
    if (fps < this.target) next = Math.max(this.opts.min, this.ratio * Math.max(0.6, Math.sqrt(fps / this.target)));
    else if (fps > this.headroom) next = Math.min(this.opts.max, this.ratio * 1.15);
    next = Math.round(next * 100) / 100;
    if (Math.abs(next - this.ratio) < 0.01) return null;
    this.ratio = next;
    this.skip = 1;
    return next;
  }
}
