/**
 * Live mode against the real server: the fake microphone (global-setup's espeak-ng sentence,
 * looped) streams to /api/live, the frames that come back move the character while it
 * "speaks", Stop saves the take, and the take is in the history like any other. Also: a
 * refused microphone says so.
 */
import { mkdirSync } from "node:fs";
import { resolve } from "node:path";
import { chromium, expect, test, type Page } from "@playwright/test";
import { chromiumArgs } from "../playwright.config";
import type { LiveReport } from "../../frontend/src/liveReport";
import { imagesDir, openViewer, state, type V3 } from "./hook";

test.describe.configure({ timeout: 180_000 });

async function live(page: Page): Promise<LiveReport | null> {
  return page.evaluate(() => window.__gesticulate?.live() ?? null);
}

const HANDS = ["LeftHand", "RightHand", "LeftForeArm", "RightForeArm", "Head"];

async function hands(page: Page): Promise<V3[]> {
  return page.evaluate((names) => names.map((n) => window.__gesticulate?.jointWorldPosition(n) ?? [0, 0, 0]), HANDS);
}

test("live: speak, the character moves with the voice, stop, the take is in the history", async ({ page }) => {
  const errors = await openViewer(page);
  await expect(page.locator("#live")).toBeEnabled();
  await page.locator("#style").fill("excited");
  await page.locator("#live").click();
  await expect(page.locator("#live-status")).toHaveAttribute("data-state", /connecting|live/);
  await expect.poll(async () => (await state(page)).live, { timeout: 30_000 }).toBe("live");
  await expect(page.locator("#live")).toHaveAttribute("aria-pressed", "true");
  await expect(page.locator("#live-status")).toContainText("behind you");

  // Frames come back and are shown (the first once the delay has passed).
  await expect.poll(async () => (await live(page))?.frames?.shown ?? -1, { timeout: 30_000, intervals: [250] }).toBeGreaterThan(30);
  const report = (await live(page)) as LiveReport;
  expect(report.delaySeconds).not.toBeNull();
  expect(report.samplesSent).toBeGreaterThan(16000);
  expect((await state(page)).idle).toBe(false);

  // The character moves: the hands and head over 3 s of live frames.
  const seen: V3[][] = [];
  for (let i = 0; i < 12; i++) {
    seen.push(await hands(page));
    await page.waitForTimeout(250);
  }
  const travel = Math.max(...HANDS.map((_, j) => Math.max(...seen.map((p) => Math.hypot(...(p[j] as V3).map((v, k) => v - ((seen[0]?.[j] as V3)[k] as number)))))));
  console.log(`live: joints travelled up to ${travel.toFixed(1)} cm over 3 s; ${JSON.stringify({ ...report.frames, firstShownAt: report.frames?.firstShownAt.length })}`);
  expect(travel).toBeGreaterThan(1);
  const after = (await live(page)) as LiveReport;
  // Shown on time: most frames were not late (a shared machine may skip a few).
  expect(after.frames?.late ?? 0).toBeLessThan((after.frames?.received ?? 0) * 0.25);

  mkdirSync(imagesDir, { recursive: true });
  await page.screenshot({ path: resolve(imagesDir, "live.png") });
  await page.screenshot({ path: test.info().outputPath("live.png") });

  // Stop: saving, then the take on the stage and in the history, downloadable.
  await page.locator("#live").click();
  await expect.poll(async () => (await state(page)).live, { timeout: 60_000 }).toBe("saved");
  await expect(page.locator("#live-status")).toHaveText("Saved: the take is in the history.");
  const takeId = (await live(page))?.takeId as string;
  expect(takeId).toMatch(/^t_/);
  await expect.poll(async () => (await state(page)).takeId, { timeout: 30_000 }).toBe(takeId);
  await expect(page.locator("#result")).toBeVisible();
  await expect(page.locator("#download-bvh")).toHaveAttribute("href", new RegExp(`${takeId}/bvh$`));
  const bvh = await page.request.get(`/api/takes/${takeId}/bvh`);
  expect(bvh.ok()).toBe(true);
  expect((await bvh.text()).startsWith("HIERARCHY")).toBe(true);
  const motion = (await (await page.request.get(`/api/takes/${takeId}/motion`)).json()) as { frames: unknown[]; fps: number };
  expect(motion.frames.length).toBeGreaterThan(30);
  await page.screenshot({ path: test.info().outputPath("live-saved.png") });
  await page.locator("#show-takes").click();
  await expect(page.locator(`#take-list button.take[data-id="${takeId}"]`)).toBeVisible();
  // Replayable: it plays on its audio clock like any take.
  await expect.poll(async () => (await state(page)).audioTime ?? 0, { timeout: 20_000 }).toBeGreaterThan(0.5);
  expect(errors).toEqual([]);
});

test("kiosk: live by default, the character moves while the visitor speaks, then back to idle", async ({ page }) => {
  const errors = await openViewer(page, "/?kiosk=1&idle=2&max=30");
  await expect.poll(async () => (await state(page)).kiosk).toBe("ready");
  await page.locator("#kiosk-button").click();
  await expect.poll(async () => (await state(page)).kiosk, { timeout: 30_000 }).toBe("live");
  await expect(page.locator("#kiosk-title")).toHaveText("Tap when done");
  await expect.poll(async () => (await live(page))?.frames?.shown ?? -1, { timeout: 30_000, intervals: [250] }).toBeGreaterThan(15);
  expect((await state(page)).idle).toBe(false);
  await page.screenshot({ path: test.info().outputPath("kiosk-live.png") });
  await page.locator("#kiosk-button").click();
  // Saved, not replayed: the visitor saw it live; then the idle reset.
  await expect.poll(async () => (await state(page)).kiosk, { timeout: 60_000 }).toBe("finished");
  expect((await live(page))?.state).toBe("saved");
  await expect.poll(async () => (await state(page)).kiosk, { timeout: 15_000 }).toBe("ready");
  expect((await state(page)).idle).toBe(true);
  expect(errors).toEqual([]);
});

test("?live=1 goes live without a click", async ({ page }) => {
  await openViewer(page, "/?live=1");
  await expect.poll(async () => (await state(page)).live, { timeout: 30_000 }).toBe("live");
  await expect.poll(async () => (await live(page))?.samplesSent ?? 0, { timeout: 10_000 }).toBeGreaterThan(8000);
  await page.locator("#live").click();
  await expect.poll(async () => (await state(page)).live, { timeout: 60_000 }).toBe("saved");
});

test("a refused microphone: says so, and live mode can be tried again", async () => {
  // A browser of its own without the fake prompt's "allow": headless Chromium then refuses the microphone.
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM_PATH ?? "/usr/bin/chromium", args: chromiumArgs.filter((a) => a !== "--use-fake-ui-for-media-stream") });
  try {
    const page = await browser.newPage({ baseURL: test.info().project.use.baseURL ?? "", viewport: { width: 1280, height: 800 } });
    await openViewer(page);
    await page.locator("#live").click();
    await expect.poll(async () => (await state(page)).live, { timeout: 15_000 }).toBe("failed");
    await expect(page.locator("#live-status")).toContainText("microphone was refused");
    await expect(page.locator("#message")).toContainText("microphone was refused");
    await expect(page.locator("#live")).toBeEnabled();
    await expect(page.locator("#live-label")).toHaveText("Live");
    expect((await state(page)).idle).toBe(true);
  } finally {
    await browser.close();
  }
});
