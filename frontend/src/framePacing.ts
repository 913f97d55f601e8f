/**
 * Frame pacing: draw a frame only once the GPU has finished the one before.
 *
 * Why: a GPU that draws slower than the page asks (SwiftShader, WebGL in software, on a machine
 * without a GPU) queues frames, about five measured here, so what is on screen lags the audio
 * clock by that many frames, and each queued frame is CPU spent after the page stopped asking
 * (the take's first motion, made on the same cores, came later by that much). A fence after each
 * frame and a skipped frame while it is unsignalled keep one frame in flight. On a real GPU the
 * fence signals before the next animation frame and nothing is skipped.
 */

/** Longest wait for a fence (ms): a browser that updates a fence's status late must still draw (10 frames a second). */
export const MAX_WAIT_MS = 100;

export class FramePacer {
  private fence: WebGLSync | null = null;
  private fencedAt = 0;

  constructor(private readonly gl: WebGL2RenderingContext | WebGLRenderingContext) {}

  /** Whether the frame before has been drawn, at `now` (ms); always true without WebGL2 fences. */
  ready(now: number): boolean {
    const gl = this.gl;
    if (this.fence === null || !("fenceSync" in gl)) return true;
    const done = gl.getSyncParameter(this.fence, gl.SYNC_STATUS) === gl.SIGNALED;
    if (!done && now - this.fencedAt < MAX_WAIT_MS) return false;
    gl.deleteSync(this.fence);
    this.fence = null;
    return true;
  }

  /** Call after drawing a frame at `now` (ms). */
  drawn(now: number): void {
    const gl = this.gl;
    if (!("fenceSync" in gl)) return;
    this.fence = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
    this.fencedAt = now;
    gl.flush();
  }
}
