/**
 * Measured, not asserted: time from upload to the first frame on screen, playback frame rate
 * in headless Chromium on software WebGL, and the gap between the animation time and
 * audio.currentTime over a whole playback. Writes test-results/measure.json.
 */
import { existsSync, mkdirSync, writeFileSync } from "node:fs";
import { loadavg } from "node:os";
import { basename, resolve } from "node:path";
import { expect, test, type Page } from "@playwright/test";
import { measureSync, openViewer, repoRoot, state, type FrameSync } from "../tests/hook";

const wav = process.env.MEASURE_WAV ? resolve(process.env.MEASURE_WAV) : resolve(repoRoot, "../shared/data/beat2/2_scott_0_1_1.wav");

async function upload(page: Page): Promise<{ id: string; uploadToFirstFrame: number; doneToFirstFrame: number }> {
  // When the final SSE event arrived (the bar turns "done"), to split server time from the page's.
  const t0 = await page.evaluate(() => {
    const bar = document.getElementById("progress") as HTMLElement;
    new MutationObserver(() => {
      if (bar.dataset.state === "done" && !bar.dataset.doneAt) bar.dataset.doneAt = String(performance.now());
    }).observe(bar, { attributes: true, attributeFilter: ["data-state"] });
    return performance.now();
  });
  await page.setInputFiles("#audio-input", wav);
  await expect.poll(async () => (await state(page)).takeId, { timeout: 800_000, intervals: [250] }).not.toBeNull();
  await expect.poll(async () => (await state(page)).firstFrameAt, { timeout: 10_000 }).not.toBeNull();
  const s = await state(page);
  const doneAt = Number(await page.locator("#progress").getAttribute("data-done-at"));
  return { id: s.takeId as string, uploadToFirstFrame: ((s.firstFrameAt as number) - t0) / 1000, doneToFirstFrame: ((s.firstFrameAt as number) - doneAt) / 1000 };
}

test("upload to first frame, frame rate, sync over a whole playback", async ({ page }) => {
  test.skip(!existsSync(wav), `no speech file ${wav}`);
  const project = test.info().project.name;
  const results: Record<string, unknown> = { project, wav: basename(wav), viewport: "1280x800", renderer: "SwiftShader (software WebGL)", loadAverageAtStart: loadavg() };
  await openViewer(page);
  // The second project plays the take the first one made (same server, same GESTICULATE_HOME).
  const earlier = project === "gpu-compositing" ? undefined : (await (await page.request.get("/api/takes")).json() as { takes: { id: string; filename: string; status: string }[] }).takes.find((t) => t.filename === basename(wav) && t.status === "done");
  let id: string;
  if (earlier) {
    id = earlier.id;
    await page.goto(`/#take=${id}`);
    await expect.poll(async () => (await state(page)).takeId, { timeout: 30_000 }).toBe(id);
  } else {
    const up = await upload(page);
    id = up.id;
    results.uploadToFirstFrameSeconds = up.uploadToFirstFrame;
    // Fetching the motion JSON and the WAV, parsing, the first draw.
    results.doneEventToFirstFrameSeconds = up.doneToFirstFrame;
  }
  const take = await page.evaluate(async (tid) => (await fetch(`/api/takes/${tid}`)).json() as Promise<Record<string, unknown>>, id);
  results.take = { id, duration: take.duration, frames: take.frames, words: take.words, segments: take.segments, timings: take.timings };

  // The whole playback, in 5 s windows, default quality (what a GPU-less kiosk gets).
  const duration = take.duration as number;
  const windows: FrameSync[] = [];
  while (((await state(page)).audioTime ?? 0) < duration - 5.5 && !(await state(page)).audioPaused) windows.push(await measureSync(page, 5000));
  const pixelRatio = (await state(page)).pixelRatio;
  const ms = (v: number) => Math.round(v * 10000) / 10;
  const summary = (ws: FrameSync[]) => ({
    windows: ws.length,
    frames: ws.reduce((a, w) => a + w.frames, 0),
    fpsMean: ws.reduce((a, w) => a + w.fps, 0) / Math.max(1, ws.length),
    fpsMin: Math.min(...ws.map((w) => w.fps)),
    // Per window quantiles: the worst window's median and p90, the overall max.
    inFrameMs: { p50: ms(Math.max(...ws.map((w) => w.inFrame.p50))), p90: ms(Math.max(...ws.map((w) => w.inFrame.p90))), max: ms(Math.max(...ws.map((w) => w.inFrame.max))) },
    betweenMs: { p50: ms(Math.max(...ws.map((w) => w.between.p50))), p90: ms(Math.max(...ws.map((w) => w.between.p90))), max: ms(Math.max(...ws.map((w) => w.between.max))), mean: ms(ws.reduce((a, w) => a + w.between.mean, 0) / Math.max(1, ws.length)) },
  });
  results.playbackDefault = { ...summary(windows), pixelRatioAtEnd: pixelRatio, perWindowFps: windows.map((w) => Math.round(w.fps * 10) / 10) };

  // The same take at full quality (MSAA, shadow map, full resolution), 15 s from the start.
  await page.goto(`/?quality=high#take=${id}`);
  await expect.poll(async () => (await state(page)).takeId, { timeout: 30_000 }).toBe(id);
  await expect.poll(async () => (await state(page)).audioTime ?? 0, { timeout: 20_000 }).toBeGreaterThan(0.5);
  const high: FrameSync[] = [];
  for (let k = 0; k < 3; k++) high.push(await measureSync(page, 5000));
  results.playbackHigh = { ...summary(high), pixelRatio: (await state(page)).pixelRatio };

  // Phone-sized viewport, default quality.
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(1500);
  const phone: FrameSync[] = [];
  for (let k = 0; k < 2; k++) phone.push(await measureSync(page, 5000));
  results.playbackPhone = summary(phone);

  results.loadAverageAtEnd = loadavg();
  console.log(JSON.stringify(results, null, 2));
  const out = resolve(repoRoot, "e2e/test-results");
  mkdirSync(out, { recursive: true });
  writeFileSync(resolve(out, `measure-${project}.json`), JSON.stringify(results, null, 2));
});
