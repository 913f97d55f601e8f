import { readFileSync } from "node:fs";
import { mkdirSync } from "node:fs";
import { resolve } from "node:path";
import { expect, test, type Page } from "@playwright/test";
import { BVHLoader } from "three/examples/jsm/loaders/BVHLoader.js";
import { imagesDir, measureSync, openViewer, speechWav, state, waitForTake } from "./hook";

test.describe.configure({ timeout: 420_000 });

const FRAME = 1 / 30;

/** Every joint's world position at time t (paused). */
async function poseAt(page: Page, t: number): Promise<number[][]> {
  await page.locator("#seek").fill(String(t));
  await expect.poll(async () => Math.abs((await state(page)).time - t)).toBeLessThan(0.01);
  return page.evaluate(() => {
    const names = ["Hips", "Spine2", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand", "LeftHandIndex3:end", "RightHandIndex3:end"];
    return names.map((n) => window.__gesticulate?.jointWorldPosition(n) ?? [0, 0, 0]);
  });
}

const maxMove = (a: number[][], b: number[][]) => Math.max(...a.map((p, i) => Math.hypot(...p.map((v, k) => v - (b[i]?.[k] ?? 0)))));

async function pause(page: Page): Promise<void> {
  if ((await state(page)).playing) await page.locator("#play").click();
  await expect.poll(async () => (await state(page)).playing).toBe(false);
}

test("upload speech: progress, play on the audio clock, timeline, gamma, downloads, re-run, history", async ({ page }) => {
  // The main screen, rendered at full quality for the docs (MSAA, shadows, full resolution).
  const errors = await openViewer(page, "/?quality=high");
  mkdirSync(imagesDir, { recursive: true });
  await expect(page.locator("#record")).toBeVisible();
  await expect(page.locator("#style-chips .chip")).not.toHaveCount(0);
  await page.waitForTimeout(300);
  await page.screenshot({ path: resolve(imagesDir, "app.png") });

  // The rest at the quality a GPU-less machine picks by itself.
  await openViewer(page);

  // A style chip fills the field; then upload.
  await page.locator("#style-chips .chip", { hasText: "excited" }).click();
  await expect(page.locator("#style")).toHaveValue("excited");
  await page.setInputFiles("#audio-input", speechWav);
  await expect(page.locator("#progress")).toBeVisible();
  // The bar names the stages and marks them as the job goes.
  await expect(page.locator("#progress-stages li")).toHaveText(["Decode", "Transcribe", "Retrieve", "Generate", "Blend", "Save"]);
  await expect(page.locator('#progress-stages li[data-state="done"]').first()).toBeVisible({ timeout: 120_000 });
  const id = await waitForTake(page);
  await expect(page.locator("#progress")).toHaveAttribute("data-state", "done");
  await expect(page.locator('#progress-stages li[data-state="done"]')).toHaveCount(6);
  const take = await page.evaluate(async (tid) => (await fetch(`/api/takes/${tid}`)).json() as Promise<Record<string, unknown>>, id);
  expect(take.status).toBe("done");
  expect(take.style).toBe("excited");

  // It plays, clocked by the audio element.
  await expect.poll(async () => (await state(page)).playing).toBe(true);
  await expect.poll(async () => (await state(page)).audioTime ?? 0, { timeout: 20_000 }).toBeGreaterThan(3);
  const sync = await measureSync(page, 1500);
  console.log(`sync after 3 s: ${JSON.stringify(sync)}`);
  expect(sync.frames).toBeGreaterThan(0);
  // Judged by the 90th percentile: on a loaded machine a single draw can outlast a frame.
  expect(sync.inFrame.p90).toBeLessThan(FRAME);

  // The automatic gamma is shown, with the slider at it.
  const gamma = take.gamma as number;
  await expect(page.locator("#gamma-auto")).toContainText(`automatic γ ${gamma.toFixed(2)}`);
  expect(Number(await page.locator("#gamma").inputValue())).toBeCloseTo(gamma, 1);

  // The pose at 1 s and at 2 s differ.
  await pause(page);
  const p1 = await poseAt(page, 1);
  const p2 = await poseAt(page, 2);
  expect(maxMove(p1, p2)).toBeGreaterThan(1);

  // Seeking moves the audio with the pose; playing on keeps them together.
  await poseAt(page, 1.5);
  let s = await state(page);
  expect(Math.abs((s.audioTime ?? -1) - 1.5)).toBeLessThan(0.01);
  await page.keyboard.press("Space");
  await expect.poll(async () => (await state(page)).playing).toBe(true);
  await expect.poll(async () => (await state(page)).audioTime ?? 0).toBeGreaterThan(2);
  const afterSeek = await measureSync(page, 600);
  console.log(`sync after a seek: ${JSON.stringify(afterSeek)}`);
  expect(afterSeek.inFrame.p90).toBeLessThan(FRAME);

  // Arrow keys step frames (paused).
  await pause(page);
  s = await state(page);
  await page.keyboard.press("ArrowRight");
  await expect.poll(async () => (await state(page)).frame).toBe(s.frame + 1);
  expect(Math.abs(((await state(page)).audioTime ?? 0) - (s.frame + 1) / 30)).toBeLessThan(0.002);

  // The timeline: one span per word and per retrieved gesture; a click jumps there.
  const motion = await page.evaluate(async (tid) => (await fetch(`/api/takes/${tid}/motion`)).json() as Promise<{ words: unknown[]; segments: { start: number }[]; frames: unknown[] }>, id);
  await expect(page.locator("#timeline")).toBeVisible();
  await expect(page.locator("#timeline .tl-span.word")).toHaveCount(motion.words.length);
  await expect(page.locator("#timeline .tl-span.gesture")).toHaveCount(motion.segments.length);
  expect(motion.words.length).toBeGreaterThan(0);
  const target = page.locator("#timeline .tl-span.word").nth(Math.floor(motion.words.length / 2));
  const start = Number(await target.getAttribute("data-start"));
  await target.click();
  await expect.poll(async () => Math.abs(((await state(page)).audioTime ?? -1) - start)).toBeLessThan(0.01);
  await expect(target).toHaveClass(/current/);
  if (motion.segments.length) {
    const g = page.locator("#timeline .tl-span.gesture").first();
    await g.click();
    await expect.poll(async () => Math.abs((await state(page)).time - Number(await g.getAttribute("data-start")))).toBeLessThan(0.01);
  }

  // A #take= link opens the take; screenshot it on a gesture, at full quality.
  await page.goto(`/?quality=high#take=${id}`);
  await expect.poll(async () => (await state(page)).takeId).toBe(id);
  await expect(page.locator("#result")).toBeVisible();
  await pause(page);
  await poseAt(page, motion.segments[0] ? motion.segments[0].start + 0.6 : 2);
  await page.waitForTimeout(400); // damped controls settle
  await page.screenshot({ path: resolve(imagesDir, "take.png") });
  await page.screenshot({ path: test.info().outputPath("take.png") });

  // Downloads: the BVH parses with three's BVHLoader and has a frame for every 1/30 s of the audio.
  const audioDuration = await page.evaluate(() => (document.getElementById("take-audio") as HTMLAudioElement).duration);
  const need = Math.ceil((take.duration as number) * 30);
  expect(Math.abs(audioDuration - (take.duration as number))).toBeLessThan(0.05);
  const [bvhDownload] = await Promise.all([page.waitForEvent("download"), page.locator("#download-bvh").click()]);
  expect(bvhDownload.suggestedFilename()).toMatch(/\.bvh$/);
  const bvhText = readFileSync(await bvhDownload.path(), "utf8");
  const bvh = new BVHLoader().parse(bvhText);
  expect(bvh.skeleton.bones.length).toBeGreaterThan(50);
  const frames = Number(/Frames:\s*(\d+)/.exec(bvhText)?.[1]);
  expect(frames).toBe(need);
  const hips = bvh.clip.tracks.find((t) => t.name.endsWith(".position"));
  expect(hips?.times.length).toBe(need);
  const [jsonDownload] = await Promise.all([page.waitForEvent("download"), page.locator("#download-json").click()]);
  expect(jsonDownload.suggestedFilename()).toMatch(/\.json$/);
  const doc = JSON.parse(readFileSync(await jsonDownload.path(), "utf8")) as { frames: unknown[]; format: string };
  expect(doc.format).toBe("gesticulate-motion");
  expect(doc.frames.length).toBe(need);

  // Re-run with another gamma: a second take, made with the chosen gamma.
  await page.locator("#gamma").fill("-0.5");
  await expect(page.locator("#gamma-value")).toHaveText("-0.50");
  await page.locator("#rerun").click();
  // While the new take streams the stage shows its motion, not yet the take (takeId null): wait for the finished one.
  const finishedOther = async () => {
    const t = (await state(page)).takeId;
    return t && t !== id ? t : null;
  };
  await expect.poll(finishedOther, { timeout: 180_000, intervals: [500] }).not.toBeNull();
  const second = (await finishedOther()) as string;
  await expect(page.locator("#gamma-auto")).toContainText("γ -0.50 (chosen)");
  const secondTake = await page.evaluate(async (tid) => (await fetch(`/api/takes/${tid}`)).json() as Promise<Record<string, unknown>>, second);
  expect(secondTake.gamma_requested).toBe(-0.5);
  expect(secondTake.style).toBe("excited");

  // History (other specs share the server): the re-run on top, then the first take; a click plays it again.
  await page.click("#show-takes");
  const rows = page.locator("#take-list button.take");
  await expect(rows.first()).toHaveAttribute("data-id", second);
  await expect(rows.first()).toHaveClass(/active/);
  await expect(rows.nth(1)).toHaveAttribute("data-id", id);
  await expect(rows.nth(1).locator(".info")).toContainText("“excited”");
  await rows.nth(1).click();
  await expect.poll(async () => (await state(page)).takeId).toBe(id);

  // Phone width: stage, controls and timeline stay usable.
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(400);
  await expect(page.locator("#play")).toBeVisible();
  await expect(page.locator("#timeline")).toBeVisible();
  await page.screenshot({ path: resolve(imagesDir, "viewer-phone-take.png"), fullPage: true });
  await page.screenshot({ path: test.info().outputPath("take-phone.png"), fullPage: true });

  expect(errors).toEqual([]);
});

test("record from the microphone, then play", async ({ page }) => {
  const errors = await openViewer(page);
  await page.click("#record");
  await expect(page.locator("#record")).toHaveAttribute("aria-pressed", "true");
  await expect(page.locator("#record-label")).toContainText("Stop · 0:0");
  await page.waitForTimeout(3500);
  await page.click("#record");
  await expect(page.locator("#record")).toHaveAttribute("aria-pressed", "false", { timeout: 180_000 });
  const id = await waitForTake(page);
  const take = await page.evaluate(async (tid) => (await fetch(`/api/takes/${tid}`)).json() as Promise<Record<string, unknown>>, id);
  expect(take.filename).toMatch(/^recording-.*\.(webm|ogg|m4a)$/);
  expect(take.duration as number).toBeGreaterThan(2.5);
  expect(take.words as number).toBeGreaterThan(0); // the fake microphone spoke the test sentence
  await expect.poll(async () => (await state(page)).audioTime ?? 0, { timeout: 20_000 }).toBeGreaterThan(1);
  expect((await state(page)).numFrames).toBe(Math.ceil((take.duration as number) * 30));

  // Errors a user can cause: a dropped file that is not audio, audio the server can't decode.
  await page.evaluate(() => {
    const dt = new DataTransfer();
    dt.items.add(new File(["hello"], "notes.txt", { type: "text/plain" }));
    window.dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true, cancelable: true }));
  });
  await expect(page.locator("#message")).toContainText("notes.txt is not an audio file");
  await page.setInputFiles("#audio-input", { name: "broken.wav", mimeType: "audio/wav", buffer: Buffer.from("RIFF\x24\0\0\0WAVEfmt garbage") });
  await expect(page.locator("#message")).toContainText("Could not make the take");
  await expect(page.locator("#progress")).toHaveAttribute("data-state", "failed");
  expect((await state(page)).takeId).toBe(id); // the take on the stage stays
  // The refused upload logs its 4xx in the console; nothing else may.
  expect(errors.filter((e) => !/status of 4\d\d/.test(e))).toEqual([]);
});
