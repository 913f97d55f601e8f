import { mkdirSync } from "node:fs";
import { resolve } from "node:path";
import { expect, test } from "@playwright/test";
import { collectErrors, imagesDir, state } from "./hook";

test.describe.configure({ timeout: 300_000 });

test("kiosk: one button, record, autoplay, reset after idle", async ({ page }) => {
  const errors = collectErrors(page);
  await page.goto("/?kiosk=1&mode=record&idle=3&max=15&quality=high");
  const button = page.locator("#kiosk-button");
  await expect(button).toBeVisible();
  // Nothing but the stage and the button.
  await expect(page.locator(".panel")).toBeHidden();
  await expect(page.locator("#controls")).toBeHidden();
  await expect.poll(async () => (await state(page)).kiosk).toBe("ready");
  await expect(page.locator("#kiosk-title")).toHaveText("Tap and speak");
  const box = await button.boundingBox();
  expect(box && box.width * box.height).toBeGreaterThan(200 * 100); // big

  await button.click();
  await expect.poll(async () => (await state(page)).kiosk).toBe("recording");
  await expect(page.locator("#kiosk-title")).toHaveText("Tap when done");
  await page.waitForTimeout(3500);
  await button.click();
  await expect.poll(async () => (await state(page)).kiosk).toBe("working");
  await expect(page.locator("#kiosk-progress")).toBeVisible();

  // The take plays by itself.
  await expect.poll(async () => (await state(page)).kiosk, { timeout: 180_000, intervals: [500] }).toBe("playing");
  const s = await state(page);
  expect(s.takeId).not.toBeNull();
  // The words as a caption, the spoken one highlighted as the audio goes.
  await expect(page.locator("#kiosk-caption span")).not.toHaveCount(0);
  await expect(page.locator("#kiosk-caption span.current")).toHaveCount(1, { timeout: 10_000 });
  await expect.poll(async () => (await state(page)).audioTime ?? 0, { timeout: 20_000 }).toBeGreaterThan(1.2);
  mkdirSync(imagesDir, { recursive: true });
  await page.screenshot({ path: resolve(imagesDir, "kiosk.png") });
  await page.screenshot({ path: test.info().outputPath("kiosk.png") });

  // Played once (no loop), then back to the start after 3 s without input.
  await expect.poll(async () => (await state(page)).kiosk, { timeout: 30_000 }).toBe("finished");
  await expect.poll(async () => (await state(page)).kiosk, { timeout: 15_000 }).toBe("ready");
  const after = await state(page);
  expect(after.sampleId).toBeNull();
  expect(after.takeId).toBeNull();
  await expect(page.locator("#kiosk-title")).toHaveText("Tap and speak");
  await expect(page.locator("#kiosk-caption span")).toHaveCount(0);
  // Idle again (a real capture, looped), never the T-pose: the arms hang.
  await expect.poll(async () => (await state(page)).idle).toBe(true);
  const [arm, hand] = await page.evaluate(() => [window.__gesticulate?.jointWorldPosition("LeftArm"), window.__gesticulate?.jointWorldPosition("LeftHand")]);
  expect((arm?.[1] ?? 0) - (hand?.[1] ?? 0)).toBeGreaterThan(10);

  // Phone width keeps the button on screen.
  await page.setViewportSize({ width: 390, height: 844 });
  await expect(button).toBeInViewport();
  await page.screenshot({ path: test.info().outputPath("kiosk-phone.png") });
  expect(errors).toEqual([]);
});
