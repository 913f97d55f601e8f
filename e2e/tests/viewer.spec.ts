import { existsSync, mkdirSync, readFileSync } from "node:fs";
import { resolve } from "node:path";
import { expect, test } from "@playwright/test";
import { dist, imagesDir, joint, openViewer, repoRoot, state } from "./hook";

/** The canonical BVH that the Python test suite writes (override like the unit test). */
const bvhFixture = process.env.GESTICULATE_BVH_FIXTURE
  ? resolve(process.env.GESTICULATE_BVH_FIXTURE)
  : resolve(repoRoot, "build/fixtures/canonical.bvh");

function bvhFrameCount(text: string): number {
  const m = /Frames:\s*(\d+)/.exec(text);
  if (!m) throw new Error("fixture BVH has no Frames: line");
  return Number(m[1]);
}

test("plays a Bandai sample", async ({ page }) => {
  const errors = await openViewer(page, "/?quality=high"); // full quality for the screenshots
  await page.click("#show-samples");
  await expect(page.locator("#sample-list")).toBeVisible();
  const samples = page.locator('button.sample[data-source="bandai"]');
  expect(await samples.count()).toBeGreaterThan(0);
  await expect(page.locator('details.group[data-source="beat2"]')).toHaveCount(1);

  // The filter narrows the list.
  await page.fill("#sample-filter", "bandai wave-right-hand");
  await expect(page.locator("#sample-count")).toContainText("/");
  const first = samples.first();
  const id = await first.getAttribute("data-id");
  expect(id).toBeTruthy();
  await first.click();

  await expect.poll(async () => (await state(page)).sampleId).toBe(id);
  await expect(first).toHaveClass(/active/);
  const s0 = await state(page);
  expect(s0.numFrames).toBeGreaterThan(10);
  expect(s0.playing).toBe(true);

  // Playback advances on its own.
  const wrist0 = await joint(page, "RightHand");
  await expect.poll(async () => (await state(page)).time, { timeout: 10_000 }).toBeGreaterThan(s0.time + 0.5);
  expect((await state(page)).frame).toBeGreaterThan(s0.frame);

  // Pause (space), then seek to two times: the wrist is elsewhere.
  await page.locator("canvas").click({ position: { x: 10, y: 10 } });
  await page.keyboard.press("Space");
  await expect.poll(async () => (await state(page)).playing).toBe(false);
  const seek = page.locator("#seek");
  await seek.fill("0");
  const wristA = await joint(page, "RightHand");
  const tB = Math.min(1.5, (s0.numFrames - 1) / 30);
  await seek.fill(String(tB));
  const sB = await state(page);
  expect(sB.time).toBeCloseTo(tB, 2);
  const wristB = await joint(page, "RightHand");
  expect(dist(wristA, wristB)).toBeGreaterThan(1);
  expect(dist(wrist0, wristB)).toBeGreaterThan(0);

  // The body stands on the floor, head up.
  const head = await joint(page, "Head");
  const hips = await joint(page, "Hips");
  expect(head[1]).toBeGreaterThan(hips[1]);
  expect(hips[1]).toBeGreaterThan(50);

  // Arrow keys step single frames.
  await page.keyboard.press("ArrowRight");
  await expect.poll(async () => (await state(page)).frame).toBe(sB.frame + 1);
  await page.keyboard.press("ArrowLeft");
  await expect.poll(async () => (await state(page)).frame).toBe(sB.frame);
  await expect(page.locator("#time")).toContainText("0:01.5");

  mkdirSync(imagesDir, { recursive: true });
  await page.waitForTimeout(300); // let damped controls settle
  await page.screenshot({ path: resolve(imagesDir, "viewer.png") });
  await page.screenshot({ path: test.info().outputPath("viewer.png") });

  // Phone width: the viewer stays usable.
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(300);
  await expect(page.locator("#play")).toBeVisible();
  await expect(page.locator("#seek")).toBeVisible();
  await page.screenshot({ path: resolve(imagesDir, "viewer-phone.png") });

  expect(errors).toEqual([]);
});

test("imports a BVH by file input and by drag and drop", async ({ page }) => {
  expect(existsSync(bvhFixture), `BVH fixture missing: ${bvhFixture} (the Python test suite writes it)`).toBe(true);
  const bvhText = readFileSync(bvhFixture, "utf8");
  const frames = bvhFrameCount(bvhText);
  const errors = await openViewer(page);

  // The backend lists its samples too.
  const listed = await page.evaluate(async () => (await fetch("/api/samples")).json() as Promise<unknown[]>);
  expect(listed.length).toBeGreaterThan(0);

  await page.setInputFiles("#bvh-input", bvhFixture);
  await expect.poll(async () => (await state(page)).sampleId).toBe("bvh:canonical.bvh");
  const s = await state(page);
  expect(s.numFrames).toBe(frames);
  if (frames > 1) {
    expect(s.playing).toBe(true);
    await expect.poll(async () => (await state(page)).time, { timeout: 10_000 }).toBeGreaterThan(0);
  }
  await expect(page.locator("#now-playing")).toContainText("canonical.bvh");
  // Retargeted and grounded: hips at standing height, feet near the floor.
  expect((await joint(page, "Hips"))[1]).toBeGreaterThan(50);
  expect((await joint(page, "LeftFoot"))[1]).toBeLessThan(30);

  // Drop the same file on the page, under another name.
  await page.evaluate((text) => {
    const dt = new DataTransfer();
    dt.items.add(new File([text], "dropped.bvh", { type: "application/octet-stream" }));
    window.dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true, cancelable: true }));
  }, bvhText);
  await expect.poll(async () => (await state(page)).sampleId).toBe("bvh:dropped.bvh");
  expect((await state(page)).numFrames).toBe(frames);
  await page.screenshot({ path: test.info().outputPath("viewer-bvh.png") });

  // A broken file shows the server's message and keeps the current motion.
  await page.setInputFiles("#bvh-input", { name: "broken.bvh", mimeType: "application/octet-stream", buffer: Buffer.from("HIERARCHY\nROOT Hips\n{\n") });
  await expect(page.locator("#message")).toBeVisible();
  await expect(page.locator("#message")).toContainText("broken.bvh");
  expect((await state(page)).sampleId).toBe("bvh:dropped.bvh");

  // The failed upload logs a 422 in the console; nothing else may.
  expect(errors.filter((e) => !/status of 4\d\d/.test(e))).toEqual([]);
});
