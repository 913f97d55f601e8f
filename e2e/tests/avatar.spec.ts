import { resolve } from "node:path";
import { expect, test, type Page } from "@playwright/test";
import { mixamoGlb } from "./glb";
import { dist, imagesDir, joint, openViewer, state, type V3 } from "./hook";

const JOINTS = ["Hips", "Head", "LeftArm", "LeftHand", "RightForeArm", "RightHand", "LeftHandIndex3", "RightHandThumb3", "LeftFoot"];

/** Largest distance (cm) between the avatar's and the mannequin's joints, in one round trip. */
async function worstGap(page: Page): Promise<number> {
  const pairs = await page.evaluate((names) => names.map((n) => [window.__gesticulate?.avatarJointWorldPosition(n) ?? null, window.__gesticulate?.jointWorldPosition(n) ?? null]), JOINTS);
  return Math.max(
    ...pairs.map(([a, m], i) => {
      if (!a || !m) throw new Error(`no ${JOINTS[i]}`);
      return dist(a as V3, m as V3); // the character stands in the capsule mannequin's place
    }),
  );
}

test.describe.configure({ timeout: 120_000 });

test("your own Mixamo-rigged GLB plays the motion by joint name in the mannequin's place", async ({ page }) => {
  const errors = await openViewer(page, "/?quality=high");
  await page.click("#show-samples");
  await page.fill("#sample-filter", "bandai wave-right-hand");
  await page.locator("button.sample").first().click();
  await expect.poll(async () => (await state(page)).numFrames).toBeGreaterThan(10);

  await page.setInputFiles("#avatar-input", { name: "mixamo-test.glb", mimeType: "model/gltf-binary", buffer: mixamoGlb(0.5) });
  await expect.poll(async () => (await state(page)).character).toBe("own:mixamo-test.glb");
  expect((await state(page)).avatarJoints).toBe(52);
  await expect(page.locator("#avatar-label")).toContainText("mixamo-test.glb");

  // Paused at several times: every checked joint of the avatar is where the mannequin's is
  // (the bind pose's A-pose arms and turned bone frames corrected, metres scaled to cm).
  await page.locator("canvas").click({ position: { x: 10, y: 10 } });
  if ((await state(page)).playing) await page.keyboard.press("Space");
  const duration = ((await state(page)).numFrames - 1) / 30;
  let worst = 0;
  let moved = 0;
  const first = await joint(page, "RightHand");
  for (const t of [0, duration * 0.3, duration * 0.6, duration * 0.9]) {
    await page.locator("#seek").fill(String(t));
    await expect.poll(async () => Math.abs((await state(page)).time - t)).toBeLessThan(0.01);
    worst = Math.max(worst, await worstGap(page));
    moved = Math.max(moved, dist(await joint(page, "RightHand"), first));
  }
  expect(moved).toBeGreaterThan(5); // the motion really moves the hand
  expect(worst).toBeLessThan(0.5); // cm

  await page.waitForTimeout(300);
  await page.screenshot({ path: resolve(imagesDir, "viewer-avatar.png") });

  // Not a GLB of a rig: a clear message, the avatar stays.
  await page.setInputFiles("#avatar-input", { name: "broken.glb", mimeType: "model/gltf-binary", buffer: Buffer.from("not a glb") });
  await expect(page.locator("#message")).toContainText("broken.glb");
  expect((await state(page)).character).toBe("own:mixamo-test.glb");
  expect(errors).toEqual([]);
});
