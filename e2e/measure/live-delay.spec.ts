/**
 * Live mode's delay, measured with timestamps (not by eye): Chromium's fake microphone plays an
 * espeak-ng recording with gaps between the words (made here, under build/e2e/); the page
 * stamps the capture time of every 10 ms it sends (its loudness beside it) and the time each
 * session frame was first on screen (testHook `live()`). A syllable onset is a 10 ms stretch
 * that is loud after 150 ms of quiet; its delay is from its capture to the first render of the
 * frame that holds it (or of a later one, when that frame was skipped as late), plus the
 * microphone track's input latency (capture to delivery, which comes before the page's stamp).
 * Target: p90 <= 1.5 s (issue 18). Once per measure.config.ts project (the page's frame rate is
 * part of the delay); writes test-results/live-delay-<project>.json with the machine's load.
 *
 * MEASURE_LIVE_SECONDS (default 30) sets how long it speaks (600: the page's heap over 10 minutes); MEASURE_LIVE_SESSIONS=N (N > 1) also
 * runs N sessions at once, one page each, and reports the delay per session.
 */
import { execFileSync } from "node:child_process";
import { mkdirSync, writeFileSync } from "node:fs";
import { loadavg } from "node:os";
import { resolve } from "node:path";
import { chromium, expect, test, type Browser, type Page } from "@playwright/test";
import { chromiumArgs } from "../playwright.config";
import type { LiveReport } from "../../frontend/src/liveReport";
import { openViewer, repoRoot, state } from "../tests/hook";

const wav = resolve(repoRoot, "build/e2e/live-words.wav");
const TEXT = "Look at this. Here is one idea, and here is another one. We go up, then down, and back again. Thank you all for coming today.";
const seconds = Number(process.env.MEASURE_LIVE_SECONDS ?? 30);
const sessions = Number(process.env.MEASURE_LIVE_SESSIONS ?? 1);
const TARGET_P90_S = 1.5;

test.describe.configure({ timeout: 300_000 + seconds * 4000 });

interface Delays {
  readonly onsets: number;
  readonly p50: number;
  readonly p90: number;
  readonly max: number;
  readonly mean: number;
}

/** Onsets in the loudness (10 ms stretches): loud after 150 ms of quiet. */
function onsets(envelope: readonly number[]): number[] {
  const sorted = [...envelope].sort((a, b) => a - b);
  const loud = Math.max(0.01, 0.15 * (sorted[Math.floor(sorted.length * 0.95)] ?? 0));
  const out: number[] = [];
  for (let b = 15; b < envelope.length; b++) {
    if ((envelope[b] as number) < loud) continue;
    if (envelope.slice(b - 15, b).every((v) => v < loud / 2)) out.push(b);
  }
  return out;
}

function quantiles(v: readonly number[]) {
  const s = [...v].sort((a, b) => a - b);
  const q = (p: number) => Number((s[Math.min(s.length - 1, Math.floor(p * s.length))] ?? Number.NaN).toFixed(1));
  return { n: s.length, min: q(0), p10: q(0.1), p50: q(0.5), p90: q(0.9) };
}

/** Each onset's delay from capture to the first render of its frame, s. */
function delays(r: LiveReport): { values: number[]; summary: Delays } {
  const fps = r.fps as number;
  const shown = r.frames?.firstShownAt ?? [];
  const values: number[] = [];
  for (const b of onsets(r.envelope)) {
    const frame = Math.floor(((b * r.envelopeBlock) / 16000) * fps);
    const at = shown[frame];
    if (at !== undefined) values.push((at - (r.envelopeAt[b] as number)) / 1000);
  }
  const s = [...values].sort((a, b) => a - b);
  const q = (p: number) => s[Math.min(s.length - 1, Math.floor(p * s.length))] ?? Number.NaN;
  return { values, summary: { onsets: s.length, p50: q(0.5), p90: q(0.9), max: s[s.length - 1] ?? Number.NaN, mean: s.reduce((a, b) => a + b, 0) / Math.max(1, s.length) } };
}

async function report(page: Page): Promise<LiveReport> {
  const r = await page.evaluate(() => window.__gesticulate?.live() ?? null);
  if (!r) throw new Error("no live session on the page");
  return r;
}

/** Start live on `page`, speak for `seconds`, and stop; the report taken just before the stop. */
async function speak(page: Page): Promise<{ report: LiveReport; saved: boolean; renderFps: number; heapMiB: number[] }> {
  await page.locator("#live").click();
  await expect.poll(async () => (await state(page)).live, { timeout: 60_000 }).toBe("live");
  const r0 = (await state(page)).renderCount;
  // The page's JS heap every 10 s (Chromium's performance.memory): flat over a long session, or not.
  const heapMiB: number[] = [];
  const t0 = Date.now();
  while (Date.now() - t0 < seconds * 1000) {
    heapMiB.push(await page.evaluate(() => ((performance as Performance & { memory?: { usedJSHeapSize: number } }).memory?.usedJSHeapSize ?? 0) / 2 ** 20));
    await page.waitForTimeout(Math.min(10_000, Math.max(0, seconds * 1000 - (Date.now() - t0))));
  }
  const renderFps = ((await state(page)).renderCount - r0) / ((Date.now() - t0) / 1000);
  const r = await report(page);
  // Stop it (unless the server already ended it: the time limit, a fault; a click would start another).
  if ((await state(page)).live === "live") await page.locator("#live").click();
  await expect.poll(async () => (await state(page)).live, { timeout: 120_000 }).not.toBe("stopping");
  const end = await report(page);
  return { report: { ...r, state: end.state, text: end.text, takeId: end.takeId }, saved: end.state === "saved", renderFps, heapMiB };
}

function figures(r: LiveReport, saved: boolean, renderFps: number, heapMiB: readonly number[]) {
  const d = delays(r);
  const f = r.frames;
  return {
    renderFps: Number(renderFps.toFixed(1)), heapMiB: heapMiB.map((v) => Number(v.toFixed(1))), session: r.session, end: r.text, delaySeconds: r.delaySeconds, spokeS: r.samplesSent / 16000, saved, words: r.words.length,
    framesReceived: f?.received ?? 0, framesLate: f?.late ?? 0, framesEarly: f?.early ?? 0, heldRenders: f?.heldRenders ?? 0,
    messageSlackMs: quantiles(f?.messageSlackMs ?? []),
    firstFrameAfterReadyS: r.readyAt !== null && f && f.firstShownAt.length ? ((f.firstShownAt[0] as number) - r.readyAt) / 1000 : null,
    // The page stamps a sample when it has it; the track's input latency comes before that.
    inputLatencyMs: r.inputLatencyMs,
    p90WithInputLatencyS: d.summary.p90 + (r.inputLatencyMs ?? 0) / 1000,
    delay: d.summary, delays: d.values.map((v) => Number(v.toFixed(4))),
  };
}

let browser: Browser;

test.beforeAll(async () => {
  mkdirSync(resolve(repoRoot, "build/e2e"), { recursive: true });
  // 250 ms between the words: every word's first syllable is a clean onset.
  execFileSync("espeak-ng", ["-s", "140", "-g", "25", "-w", wav, TEXT]);
  // The project's flags (measure.config.ts: the e2e ones, or with the CPU compositing the page), this microphone.
  const args = test.info().project.use.launchOptions?.args ?? chromiumArgs;
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM_PATH ?? "/usr/bin/chromium",
    args: [...args.filter((a) => !a.startsWith("--use-file-for-fake-audio-capture")), `--use-file-for-fake-audio-capture=${wav}`, "--enable-precise-memory-info"],
  });
});

test.afterAll(async () => browser?.close());

function write(name: string, results: unknown): void {
  console.log(JSON.stringify(results, (k, v: unknown) => (k === "delays" ? undefined : v), 1));
  const out = resolve(repoRoot, "e2e/test-results");
  mkdirSync(out, { recursive: true });
  writeFileSync(resolve(out, name), JSON.stringify(results, null, 1) + "\n");
}

test("live: syllable onset in the microphone to its frames on screen", async ({ baseURL }) => {
  const project = test.info().project.name;
  const page = await browser.newPage({ baseURL: baseURL ?? "", viewport: { width: 1280, height: 800 } });
  await openViewer(page);
  const loadBefore = loadavg();
  const { report: r, saved, renderFps, heapMiB } = await speak(page);
  const results = { project, wav: "espeak-ng, 140 wpm, 250 ms word gaps", seconds, ...figures(r, saved, renderFps, heapMiB), targetP90S: TARGET_P90_S, loadAverageBefore: loadBefore, loadAverageAfter: loadavg() };
  write(`live-delay-${project}.json`, results);
  expect(results.delay.onsets).toBeGreaterThanOrEqual(10);
  expect(results.p90WithInputLatencyS).toBeLessThanOrEqual(TARGET_P90_S);
  await page.close();
});

test("live: sessions at once, the delay of each", async ({ baseURL }) => {
  // With the page composited by the CPU: N pages draw at a rate that leaves the server its share.
  test.skip(test.info().project.name !== "software-compositing" || sessions < 2, "MEASURE_LIVE_SESSIONS=N (N > 1) runs it");
  const pages: Page[] = [];
  for (let i = 0; i < sessions; i++) {
    // A context each: separate pages, as separate visitors would be.
    const context = await browser.newContext({ baseURL: baseURL ?? "", viewport: { width: 640, height: 400 } });
    const page = await context.newPage();
    await openViewer(page);
    pages.push(page);
  }
  const loadBefore = loadavg();
  const health: number[] = [];
  const probe = setInterval(() => {
    const t0 = performance.now();
    void fetch(`${baseURL}/api/health`).then(() => health.push(performance.now() - t0));
  }, 500);
  const runs = await Promise.all(pages.map((p) => speak(p)));
  clearInterval(probe);
  const h = [...health].sort((a, b) => a - b);
  const results = {
    sessions, seconds, perSession: runs.map((x) => figures(x.report, x.saved, x.renderFps, x.heapMiB)), targetP90S: TARGET_P90_S,
    healthMs: { n: h.length, p50: h[Math.floor(h.length / 2)] ?? null, max: h[h.length - 1] ?? null },
    loadAverageBefore: loadBefore, loadAverageAfter: loadavg(),
  };
  write("live-delay-sessions.json", results);
  for (const s of results.perSession) expect(s.p90WithInputLatencyS).toBeLessThanOrEqual(TARGET_P90_S);
  for (const p of pages) await p.context().close();
});
