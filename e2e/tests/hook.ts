/** Shared by the e2e specs: paths and the app's test hook (`window.__gesticulate`). */
import { expect, type Page } from "@playwright/test";
import type { ViewerState } from "../../frontend/src/testHook";

export { imagesDir, repoRoot, speechWav } from "../paths";

export type V3 = [number, number, number];

export async function state(page: Page): Promise<ViewerState> {
  return page.evaluate(() => {
    const hook = window.__gesticulate;
    if (!hook) throw new Error("window.__gesticulate is not installed");
    return hook.state();
  });
}

export async function joint(page: Page, name: string): Promise<V3> {
  const p = await page.evaluate((n) => window.__gesticulate?.jointWorldPosition(n) ?? null, name);
  if (!p) throw new Error(`no joint ${name}`);
  return p;
}

export const dist = (a: V3, b: V3): number => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

/** Collect page errors and console errors from now on. */
export function collectErrors(page: Page): string[] {
  const errors: string[] = [];
  page.on("pageerror", (e) => errors.push(`pageerror: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") errors.push(`console: ${m.text()}`);
  });
  return errors;
}

/** Open the app, collecting page errors; resolves once the sample list is in. */
export async function openViewer(page: Page, path = "/"): Promise<string[]> {
  const errors = collectErrors(page);
  await page.goto(path);
  await expect(page.locator("#sample-list")).toHaveAttribute("data-loaded", "true");
  await expect(page.locator("#server-status")).toHaveAttribute("data-ok", "true");
  return errors;
}

/** Wait until a take is on the stage (synthesis included: minutes on a slow machine). */
export async function waitForTake(page: Page, timeout = 180_000): Promise<string> {
  await expect.poll(async () => (await state(page)).takeId, { timeout, intervals: [500] }).not.toBeNull();
  return (await state(page)).takeId as string;
}

export interface FrameSync {
  /** Frames looked at. */
  readonly frames: number;
  /**
   * |animation time - audio.currentTime| read in each animation frame right after the app drew
   * it (so it includes the time the draw took), s: median, 90th percentile, max.
   */
  readonly inFrame: Quantiles;
  /** The same read at random moments between frames: also the age of the frame on screen, s. */
  readonly between: Quantiles;
  /** Frames drawn per second meanwhile. */
  readonly fps: number;
}

export interface Quantiles {
  readonly p50: number;
  readonly p90: number;
  readonly max: number;
  readonly mean: number;
}

/**
 * Watch playback for `ms`: in every animation frame (after the app drew its own, so both see
 * one frame's clock) and at timer ticks between frames, compare the hook's animation time with
 * the audio element's currentTime.
 */
export async function measureSync(page: Page, ms: number): Promise<FrameSync> {
  return page.evaluate(async (duration) => {
    const hook = window.__gesticulate;
    if (!hook) throw new Error("no hook");
    const inFrame: number[] = [];
    const between: number[] = [];
    const stats = (v: number[]) => {
      const s = [...v].sort((a, b) => a - b);
      const q = (p: number) => s[Math.min(s.length - 1, Math.floor(p * s.length))] ?? 0;
      return { p50: q(0.5), p90: q(0.9), max: s[s.length - 1] ?? 0, mean: s.reduce((a, b) => a + b, 0) / Math.max(1, s.length) };
    };
    const r0 = hook.state().renderCount;
    const t0 = performance.now();
    await new Promise<void>((resolve) => {
      const onFrame = () => {
        const s = hook.state();
        if (s.audioTime !== null && !s.audioPaused) inFrame.push(Math.abs(s.time - s.audioTime));
        if (performance.now() - t0 < duration) requestAnimationFrame(onFrame);
        else resolve();
      };
      requestAnimationFrame(onFrame);
      const tick = () => {
        const s = hook.state();
        if (s.audioTime !== null && !s.audioPaused) between.push(Math.abs(s.time - s.audioTime));
        if (performance.now() - t0 < duration) setTimeout(tick, 7 + Math.random() * 20);
      };
      setTimeout(tick, 5);
    });
    const fps = ((hook.state().renderCount - r0) * 1000) / (performance.now() - t0);
    return { frames: inFrame.length, inFrame: stats(inFrame), between: stats(between), fps };
  }, ms);
}
