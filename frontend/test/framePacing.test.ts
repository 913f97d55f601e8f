import { describe, expect, it } from "vitest";
import { FramePacer, MAX_WAIT_MS } from "../src/framePacing";

/** The part of WebGL2 the pacer uses: fences whose status the test sets. */
class FakeGl {
  readonly SYNC_GPU_COMMANDS_COMPLETE = 0x9117;
  readonly SYNC_STATUS = 0x9114;
  readonly SIGNALED = 0x9119;
  readonly UNSIGNALED = 0x9118;
  signalled = new Set<object>();
  live = new Set<object>();
  flushes = 0;
  fenceSync(): object {
    const fence = {};
    this.live.add(fence);
    return fence;
  }
  getSyncParameter(fence: object): number {
    return this.signalled.has(fence) ? this.SIGNALED : this.UNSIGNALED;
  }
  deleteSync(fence: object): void {
    this.live.delete(fence);
  }
  flush(): void {
    this.flushes++;
  }
}

describe("FramePacer", () => {
  it("holds the next frame until the GPU finished the one before, then frees its fence", () => {
    const gl = new FakeGl();
    const pacer = new FramePacer(gl as unknown as WebGL2RenderingContext);
    expect(pacer.ready(0)).toBe(true);
    pacer.drawn(0);
    expect(gl.flushes).toBe(1);
    expect(pacer.ready(16)).toBe(false);
    expect(pacer.ready(33)).toBe(false);
    const [fence] = [...gl.live];
    gl.signalled.add(fence as object);
    expect(pacer.ready(50)).toBe(true);
    expect(gl.live.size).toBe(0);
    expect(pacer.ready(66)).toBe(true);
  });

  it("draws anyway once a fence has been waited for MAX_WAIT_MS", () => {
    const gl = new FakeGl();
    const pacer = new FramePacer(gl as unknown as WebGL2RenderingContext);
    pacer.drawn(1000);
    expect(pacer.ready(1000 + MAX_WAIT_MS - 1)).toBe(false);
    expect(pacer.ready(1000 + MAX_WAIT_MS)).toBe(true);
    expect(gl.live.size).toBe(0);
  });

  it("never holds a frame on WebGL 1 (no fences)", () => {
    const gl = { flush: () => undefined } as unknown as WebGLRenderingContext;
    const pacer = new FramePacer(gl);
    pacer.drawn(0);
    expect(pacer.ready(1)).toBe(true);
  });
});
