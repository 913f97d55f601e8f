/**
 * Streamed takes in the page: playback starts from the first piece, with the take's audio as
 * the clock, long before the take is finished; a seek past the motion that has arrived waits
 * with a visible note, then plays on; the finished take goes on from where the stream was.
 * Needs a long speech file (the 64 s BEAT2 take of ../shared/data, or MEASURE_WAV).
 */
import { existsSync } from "node:fs";
import { basename, resolve } from "node:path";
import { expect, test, type Page } from "@playwright/test";
import { openViewer, repoRoot, state } from "./hook";

test.describe.configure({ timeout: 600_000 });


/** The fields of the page's `window.__gesticulateStream` (frontend/src/streamPlayer.ts `StreamStats`) read here. */
interface StreamStats {
  createdAt: number;
  firstPieceAt: number | null;
  firstFrameAt: number | null;
  doneAt: number | null;
  pieces: number;
  stalls: number;
  seekWaits: number;
}
type WithStream = { __gesticulateStream?: StreamStats };

const wav = process.env.MEASURE_WAV ? resolve(process.env.MEASURE_WAV) : resolve(repoRoot, "../shared/data/beat2/2_scott_0_1_1.wav");

const stats = (page: Page) => page.evaluate((): StreamStats | null => (window as unknown as WithStream).__gesticulateStream ?? null);
const audioTime = (page: Page) => page.evaluate(() => (document.getElementById("take-audio") as HTMLAudioElement).currentTime);

test("a streamed take plays from its first piece; a seek past what arrived waits visibly", async ({ page }) => {
  test.skip(!existsSync(wav), `no speech file ${wav}`);
  const errors = await openViewer(page);
  await page.setInputFiles("#audio-input", wav);
  await expect.poll(async () => (await stats(page))?.firstFrameAt ?? null, { timeout: 300_000, intervals: [100] }).not.toBeNull();
  const first = (await stats(page)) as StreamStats;
  expect(first.doneAt).toBeNull(); // playing while the take is still being made
  // On the stage, but not yet as the take (takeId stays null until the finished take is shown).
  expect((await state(page)).sampleId).toBe(`file:${basename(wav)}`);
  expect((await state(page)).takeId).toBeNull();
  await expect.poll(() => audioTime(page), { timeout: 20_000 }).toBeGreaterThan(0.5);

  // Seek near the end: the motion there is not made yet, so playback waits and says so.
  await page.evaluate(() => {
    (document.getElementById("take-audio") as HTMLAudioElement).currentTime = 60;
  });
  const note = page.locator(".stream-wait");
  await expect(note).toBeVisible({ timeout: 5_000 });
  await expect(note).toContainText("Waiting for the motion");
  expect(await page.evaluate(() => (document.getElementById("take-audio") as HTMLAudioElement).paused)).toBe(true);
  // It plays on by itself once the motion is there (or the finished take takes over from there).
  await expect.poll(() => audioTime(page), { timeout: 300_000, intervals: [250] }).toBeGreaterThan(60.5);
  expect((await stats(page))?.seekWaits).toBeGreaterThanOrEqual(1);
  // The finished take replaces the streamed motion: all its frames, the same take on the stage.
  await expect.poll(async () => (await state(page)).takeId, { timeout: 300_000, intervals: [500] }).not.toBeNull();
  const id = (await state(page)).takeId as string;
  const fetchTake = () => page.evaluate(async (tid) => (await fetch(`/api/takes/${tid}`)).json() as Promise<Record<string, unknown>>, id);
  await expect.poll(async () => (await fetchTake()).status, { timeout: 300_000, intervals: [500] }).toBe("done");
  const take = await fetchTake();
  expect(take.filename).toBe(basename(wav));
  await expect.poll(async () => (await state(page)).numFrames, { timeout: 20_000 }).toBe(take.frames);
  expect((await state(page)).takeId).toBe(id);
  expect(errors).toEqual([]);
});
