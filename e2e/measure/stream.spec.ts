/**
 * Measured, not asserted: a streamed upload of the 64 s BEAT2 speech (or MEASURE_WAV): first
 * gesture on screen after the upload completed (the take accepted), the first piece, the take
 * finished, and whether playback from the first piece ever waited for motion (it must not).
 * Writes test-results/stream-measure-<project>.json with the load average before and after, the
 * worker's own timings (its clock starts with its streamed run) and where playback waited, if it did.
 * Runs in both projects (each makes its own take): the compositor's cost differs between them.
 */
import { existsSync, mkdirSync, writeFileSync } from "node:fs";
import { loadavg } from "node:os";
import { basename, resolve } from "node:path";
import { expect, test } from "@playwright/test";
import { openViewer, repoRoot, state } from "../tests/hook";


/** The fields of the page's `window.__gesticulateStream` (frontend/src/streamPlayer.ts `StreamStats`) read here. */
interface StreamStats {
  takeId: string;
  createdAt: number;
  firstPieceAt: number | null;
  firstFrameAt: number | null;
  playingAt: number | null;
  doneAt: number | null;
  pieces: number;
  stalls: number;
  stallsAt: { time: number; madeTo: number }[];
  seekWaits: number;
}
type WithStream = { __gesticulateStream?: StreamStats };

const wav = process.env.MEASURE_WAV ? resolve(process.env.MEASURE_WAV) : resolve(repoRoot, "../shared/data/beat2/2_scott_0_1_1.wav");

test("streamed upload: first gesture on screen, stalls, total", async ({ page }) => {
  test.skip(!existsSync(wav), `no speech file ${wav}`);
  await openViewer(page);
  const loadBefore = loadavg();
  await page.setInputFiles("#audio-input", wav);
  const stats = () => page.evaluate((): StreamStats | null => (window as unknown as WithStream).__gesticulateStream ?? null);
  await expect.poll(async () => (await stats())?.firstFrameAt ?? null, { timeout: 600_000, intervals: [250] }).not.toBeNull();
  await expect.poll(async () => (await state(page)).takeId, { timeout: 600_000 }).not.toBeNull();
  // Play to the end: a stall would be counted on the way.
  const duration = await page.evaluate(() => (document.getElementById("take-audio") as HTMLAudioElement).duration);
  await expect.poll(async () => (await state(page)).audioTime ?? 0, { timeout: 300_000, intervals: [500] }).toBeGreaterThan(duration - 1.5);
  const s = await stats();
  if (!s || s.firstFrameAt === null || s.firstPieceAt === null || s.doneAt === null) throw new Error("no streamed take");
  const timeOrigin = await page.evaluate(() => performance.timeOrigin);
  // The worker's own clock (from the start of its streamed run): where the page's figure differs, the rest is hand-over and delivery.
  const take = (await (await page.request.get(`/api/takes/${s.takeId}`)).json()) as { timings?: Record<string, number> };
  const results = {
    wav: basename(wav), durationS: duration, takeAcceptedAtEpochS: (timeOrigin + s.createdAt) / 1000,
    firstGestureAfterUploadS: (s.firstFrameAt - s.createdAt) / 1000,
    speechPlayingAfterUploadS: s.playingAt === null ? null : (s.playingAt - s.createdAt) / 1000, firstPieceAfterUploadS: (s.firstPieceAt - s.createdAt) / 1000,
    takeFinishedAfterUploadS: (s.doneAt - s.createdAt) / 1000, pieces: s.pieces, stalls: s.stalls, stallsAt: s.stallsAt, seekWaits: s.seekWaits,
    serverTimingsS: take.timings ?? null,
    loadAverageBefore: loadBefore, loadAverageAfter: loadavg(),
  };
  console.log(JSON.stringify(results, null, 1));
  const out = resolve(repoRoot, "e2e/test-results");
  mkdirSync(out, { recursive: true });
  writeFileSync(resolve(out, `stream-measure-${test.info().project.name}.json`), JSON.stringify(results, null, 1) + "\n");
});
