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

export class FramePacer {
  private fence: WebGLSync | null = null;

  constructor(private readonly gl: WebGL2RenderingContext | WebGLRenderingContext) {}

  /** Whether the frame before has been drawn (always true without WebGL2 fences). */
  ready(): boolean {
    const gl = this.gl;
    if (this.fence === null || !("fenceSync" in gl)) return true;
    if (gl.getSyncParameter(this.fence, gl.SYNC_STATUS) !== gl.SIGNALED) return false;
    gl.deleteSync(this.fence);
    this.fence = null;
    return true;
  }

  /** Call after drawing a frame. */
  drawn(): void {
    const gl = this.gl;
    if (!("fenceSync" in gl)) return;
    this.fence = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
    gl.flush();
  }
}
