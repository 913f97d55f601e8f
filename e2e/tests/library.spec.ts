import { mkdirSync } from "node:fs";
import { resolve } from "node:path";
import { expect, test, type Page } from "@playwright/test";
import { dist, imagesDir, joint, openViewer, state, type V3 } from "./hook";

const TIPS = ["RightHandIndex3:end", "LeftHandIndex3:end"] as const;

/** Seek (paused) and read both index fingertips. */
async function tipsAt(page: Page, t: number): Promise<[V3, V3]> {
  await page.locator("#seek").fill(String(t));
  await expect.poll(async () => Math.abs((await state(page)).time - t)).toBeLessThan(0.02);
  return [await joint(page, TIPS[0]), await joint(page, TIPS[1])];
}

test("gesture library: filter, play a FINGERS_THREE unit, fingertips move", async ({ page }) => {
  const errors = await openViewer(page, "/?quality=high"); // full quality for the screenshots

  // Samples | Library switch.
  await page.click("#show-library");
  await expect(page.locator("#show-library")).toHaveAttribute("aria-pressed", "true");
  await expect(page.locator("#sample-list")).toBeHidden();
  await expect(page.locator("#library-list")).toHaveAttribute("data-loaded", "true");
  expect(new URL(page.url()).hash).toBe("#library");

  // Every unit listed, grouped by type with counts.
  const listed = await page.evaluate(async () => (await fetch("/api/library")).json() as Promise<{ id: string; type: string }[]>);
  expect(listed.length).toBeGreaterThan(0);
  await expect(page.locator("#library-count")).toHaveText(String(listed.length));
  expect(await page.locator("#library-list button.unit").count()).toBe(listed.length);
  const types = new Set(listed.map((u) => u.type));
  await expect(page.locator("#library-list details.group")).toHaveCount(types.size);
  const threeGroup = page.locator('#library-list details.group[data-type="FINGERS_THREE"]');
  await expect(threeGroup.locator("summary")).toContainText("Fingers three");
  await expect(threeGroup.locator(".badge")).toHaveText(String(listed.filter((u) => u.type === "FINGERS_THREE").length));

  // Filter for "three": fewer units, the matching groups open.
  await page.fill("#library-filter", "three");
  await expect(page.locator("#library-count")).toContainText(`/ ${listed.length}`);
  const units = page.locator('#library-list button.unit[data-type="FINGERS_THREE"]');
  await expect(units.first()).toBeVisible();
  expect(await units.count()).toBeGreaterThan(0);
  expect(await page.locator("#library-list button.unit").count()).toBeLessThan(listed.length);
  await expect(units.first().locator(".info")).toContainText(/\d:\d\d\.\d/);

  // Keyboard: ↓ from the filter reaches the first row.
  await page.focus("#library-filter");
  await page.keyboard.press("ArrowDown");
  await expect(page.locator("#library-list button.unit").first()).toBeFocused();

  // Play the first FINGERS_THREE unit.
  const id = await units.first().getAttribute("data-id");
  expect(id).toMatch(/FINGERS_THREE/);
  await units.first().click();
  await expect.poll(async () => (await state(page)).sampleId).toBe(`library:${id}`);
  await expect(units.first()).toHaveClass(/active/);
  expect(new URL(page.url()).hash).toBe(`#library=${id}`);
  const card = page.locator("#unit-card");
  await expect(card).toBeVisible();
  await expect(card.locator(".card-title")).toHaveText("Fingers three");
  await expect(card.locator(".card-description")).toContainText(/three/i);
  expect(await card.locator(".card-sentences li").count()).toBeGreaterThan(0);
  await expect(page.locator("#now-playing")).toContainText(id as string);

  // Playback advances.
  const s0 = await state(page);
  expect(s0.playing).toBe(true);
  expect(s0.numFrames).toBeGreaterThan(10);
  await expect.poll(async () => (await state(page)).time, { timeout: 10_000 }).toBeGreaterThan(s0.time + 0.3);

  // Pause, then scan the unit: an index fingertip travels (the hand comes up to count).
  await page.locator("canvas").click({ position: { x: 10, y: 10 } });
  await page.keyboard.press("Space");
  await expect.poll(async () => (await state(page)).playing).toBe(false);
  const duration = (s0.numFrames - 1) / 30;
  const [right0, left0] = await tipsAt(page, 0);
  let moved = 0;
  let peak = { t: 0, y: -Infinity };
  for (let k = 1; k <= 8; k++) {
    const t = (duration * k) / 9;
    const [r, l] = await tipsAt(page, t);
    moved = Math.max(moved, dist(r, right0), dist(l, left0));
    const y = Math.max(r[1], l[1]);
    if (y > peak.y) peak = { t, y };
  }
  expect(moved).toBeGreaterThan(10);

  // Screenshot at the height of the gesture.
  await tipsAt(page, peak.t);
  mkdirSync(imagesDir, { recursive: true });
  await page.waitForTimeout(400); // let damped controls settle
  await page.screenshot({ path: resolve(imagesDir, "library.png") });

  // Escape closes the card; phone width keeps list, card and controls usable.
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(300);
  await expect(card).toBeVisible();
  await expect(page.locator("#play")).toBeVisible();
  await expect(page.locator("#library-filter")).toBeVisible();
  await page.screenshot({ path: test.info().outputPath("library-phone.png") });
  await page.locator("canvas").click({ position: { x: 5, y: 300 } });
  await page.keyboard.press("Escape");
  await expect(card).toBeHidden();

  // #library=<id> opens a unit directly, and a sample hides the card.
  const direct = listed[listed.length - 1]?.id ?? "";
  await page.goto(`/#library=${encodeURIComponent(direct)}`);
  await expect.poll(async () => (await state(page)).sampleId).toBe(`library:${direct}`);
  await expect(page.locator("#library-filter")).toHaveValue(""); // the link cleared the filter that hid it
  await expect(page.locator(`#library-list button.unit[data-id="${direct}"]`)).toHaveClass(/active/);
  await expect(page.locator(`#library-list button.unit[data-id="${direct}"]`)).toBeVisible(); // its group opened
  await expect(card).toBeVisible();
  await page.click("#show-samples");
  await expect(page.locator("#sample-list")).toBeVisible();
  await page.locator("#sample-list button.sample").first().click();
  await expect(card).toBeHidden();

  expect(errors).toEqual([]);
});
