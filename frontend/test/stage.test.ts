import { describe, expect, it } from "vitest";
import { ResolutionGovernor } from "../src/resolution";
import { isSoftwareRenderer, renderQuality } from "../src/stage";

describe("render quality", () => {
  it("recognises software renderers", () => {
    expect(isSoftwareRenderer("ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) (0x0000C0DE)), SwiftShader driver)")).toBe(true);
    expect(isSoftwareRenderer("llvmpipe (LLVM 15.0.6, 256 bits)")).toBe(true);
    expect(isSoftwareRenderer("ANGLE (NVIDIA, NVIDIA GeForce RTX 3060 Direct3D11 vs_5_0 ps_5_0)")).toBe(false);
  });

  it("takes the URL's choice, else low on software rendering", () => {
    expect(renderQuality("?quality=high", () => "SwiftShader")).toBe("high");
    expect(renderQuality("?quality=low", () => "NVIDIA")).toBe("low");
    expect(renderQuality("", () => "SwiftShader")).toBe("low");
    expect(renderQuality("?quality=ultra", () => "Apple M2")).toBe("high");
  });
});

describe("ResolutionGovernor", () => {
  /** Feed frames at `fps` for `ms` starting at `t`; returns the last ratio set and the time reached. */
  function run(g: ResolutionGovernor, fps: (ratio: number) => number, ms: number, t = 0): { ratio: number; t: number } {
    let ratio = g.current;
    const end = t + ms;
    while (t < end) {
      t += 1000 / fps(ratio);
      const next = g.frame(t);
      if (next !== null) ratio = next;
    }
    return { ratio, t };
  }

  it("lowers the ratio when frames are slow, never below the floor", () => {
    const g = new ResolutionGovernor({ min: 0.5, max: 1 });
    const { ratio } = run(g, () => 10, 20_000);
    expect(ratio).toBe(0.5);
  });

  it("settles where a fill-bound renderer reaches the target", () => {
    // Frame time proportional to pixels: 20 fps at full resolution, 45 at 2/3.
    const g = new ResolutionGovernor({ min: 0.3, max: 1, target: 40 });
    const { ratio } = run(g, (r) => 20 / (r * r), 20_000);
    expect(ratio).toBeGreaterThan(0.55);
    expect(ratio).toBeLessThan(0.75);
    expect(20 / (ratio * ratio)).toBeGreaterThanOrEqual(38);
  });

  it("keeps full resolution when frames are fast, and sharpens again when they speed up", () => {
    const fast = new ResolutionGovernor({ min: 0.5, max: 1 });
    expect(run(fast, () => 60, 10_000).ratio).toBe(1);
    const g = new ResolutionGovernor({ min: 0.5, max: 1 });
    const slow = run(g, () => 10, 10_000);
    expect(slow.ratio).toBe(0.5);
    expect(run(g, () => 120, 20_000, slow.t).ratio).toBe(1);
  });
});
