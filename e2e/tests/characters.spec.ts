/**
 * The bundled characters: the app opens on the skinned mannequin, idling on a real capture
 * (never the T-pose); each character plays a sample at three moments and counts three with
 * its fingers. One contact sheet per character in docs/images/ (three poses, then the hand).
 */
import { resolve } from "node:path";
import { expect, test, type Page } from "@playwright/test";
import { BUNDLED_CHARACTERS } from "../../frontend/src/characters";
import { dist, imagesDir, openViewer, state, type V3 } from "./hook";

test.describe.configure({ timeout: 300_000 });

async function avatarJoint(page: Page, name: string): Promise<V3> {
  const p = await page.evaluate((n) => window.__gesticulate?.avatarJointWorldPosition(n) ?? null, name);
  if (!p) throw new Error(`the character has no ${name}`);
  return p;
}

async function pauseAt(page: Page, t: number): Promise<void> {
  if ((await state(page)).playing) await page.keyboard.press("Space");
  await page.locator("#seek").fill(String(t));
  await expect.poll(async () => Math.abs((await state(page)).time - t)).toBeLessThan(0.02);
  await page.waitForTimeout(250);
}

/** The pictures side by side on a blank page, saved as one PNG. */
async function contactSheet(page: Page, shots: Buffer[], path: string): Promise<void> {
  const sheet = await page.context().newPage();
  const imgs = shots.map((b) => `<img src="data:image/png;base64,${b.toString("base64")}" style="height:420px;display:block">`).join("");
  await sheet.setContent(`<body style="margin:0;background:#fff"><div id="s" style="display:inline-flex;gap:4px">${imgs}</div></body>`);
  await sheet.locator("#s").screenshot({ path });
  await sheet.close();
}

test("the app opens on the skinned mannequin, breathing and shifting weight, not in a T-pose", async ({ page }) => {
  const errors = await openViewer(page, "/?quality=high");
  await expect.poll(async () => (await state(page)).character, { timeout: 30_000 }).toBe("mannequin-f");
  expect((await state(page)).avatarJoints).toBe(52); // every canonical joint, fingers and toes
  await expect.poll(async () => (await state(page)).idle, { timeout: 60_000 }).toBe(true);
  // Arms hang (a T-pose holds the wrists level with the shoulders).
  for (const side of ["Left", "Right"]) {
    const [arm, hand] = [await avatarJoint(page, `${side}Arm`), await avatarJoint(page, `${side}Hand`)];
    expect(arm[1] - hand[1]).toBeGreaterThan(10);
  }
  // It moves, gently: over 3 s the head and hips travel, but not like a gesture.
  const path: Record<string, V3[]> = { Head: [], Hips: [], LeftHand: [] };
  for (let i = 0; i < 12; i++) {
    for (const name of Object.keys(path)) path[name]?.push(await avatarJoint(page, name));
    await page.waitForTimeout(250);
  }
  const spread = (ps: V3[]) => Math.max(...ps.map((p) => dist(p, ps[0] as V3)));
  expect(spread(path.Head as V3[])).toBeGreaterThan(0.2);
  // A gesture takes a hand 40 cm or more; the loop's hand, held halfway to its mean pose, travels up to
  // about 20 cm in its busiest 3 s (20.1 cm seen in one CI run, where the 3 s fall in the loop depends on timing).
  expect(spread(path.LeftHand as V3[])).toBeLessThan(25);
  expect((await state(page)).numFrames).toBe(0); // nothing loaded: the idle loop is not a motion of the player
  await page.screenshot({ path: resolve(imagesDir, "character-idle.png") });
  expect(errors).toEqual([]);
});

/** The id of the library's first FINGERS_THREE unit on the right hand (ids change when the library is rebuilt). */
async function threeUnit(page: Page): Promise<string> {
  const units = (await (await page.request.get("/api/library")).json()) as { id: string; type: string; mirrored: boolean }[];
  const unit = units.find((u) => u.type === "FINGERS_THREE" && !u.mirrored);
  if (!unit) throw new Error("the library has no FINGERS_THREE unit");
  return unit.id;
}

test("every bundled character plays a sample and counts three with its fingers", async ({ page }) => {
  const errors = await openViewer(page, "/?quality=high");
  // Three poses: both hands raised, a wave, a punch (sample, fraction of its duration).
  const poses: [string, number][] = [["raise-up-both-hands_normal", 0.55], ["wave-left-hand_normal", 0.5], ["punch_normal", 0.45]];
  const sampleIds: string[] = [];
  await page.click("#show-samples");
  for (const [name] of poses) {
    await page.fill("#sample-filter", name.replace("_", " "));
    const id = await page.locator("button.sample").first().getAttribute("data-id");
    if (!id) throw new Error(`no sample ${name}`);
    sampleIds.push(id);
  }
  await page.fill("#sample-filter", "");

  for (const c of BUNDLED_CHARACTERS) {
    await page.selectOption("#character", c.id);
    await expect.poll(async () => (await state(page)).character, { timeout: 30_000 }).toBe(c.id);
    await page.click("#show-samples");
    const shots: Buffer[] = [];
    for (const [k, [, at]] of poses.entries()) {
      const sampleId = sampleIds[k] as string;
      await page.locator(`button.sample[data-id="${sampleId}"]`).click();
      await expect.poll(async () => (await state(page)).sampleId).toBe(sampleId);
      await page.keyboard.press("f");
      await pauseAt(page, (((await state(page)).numFrames - 1) / 30) * at);
      // The character's upper arms and forearms point where the canonical skeleton's do.
      const canon = async (n: string) => (await page.evaluate((x) => window.__gesticulate?.jointWorldPosition(x), n)) as V3;
      for (const [from, to] of [["LeftArm", "LeftForeArm"], ["LeftForeArm", "LeftHand"], ["RightArm", "RightForeArm"], ["RightForeArm", "RightHand"]] as const) {
        const [a0, a1, c0, c1] = [await avatarJoint(page, from), await avatarJoint(page, to), await canon(from), await canon(to)];
        const [u, v] = [a1.map((x, i) => x - (a0[i] as number)), c1.map((x, i) => x - (c0[i] as number))];
        expect(u.reduce((s, x, i) => s + x * (v[i] as number), 0) / (Math.hypot(...u) * Math.hypot(...v))).toBeGreaterThan(0.99);
      }
      shots.push(await page.locator("#viewport").screenshot());
    }

    // Counting three: index, middle and ring straight, pinky and thumb folded (the first right-hand unit).
    const three = await threeUnit(page);
    await page.goto(`/?quality=high&character=${c.id}#library=${three}`);
    await expect.poll(async () => (await state(page)).character, { timeout: 30_000 }).toBe(c.id);
    await expect.poll(async () => (await state(page)).sampleId).toBe(`library:${three}`);
    const unitDuration = ((await state(page)).numFrames - 1) / 30;
    await pauseAt(page, unitDuration * 0.5);
    const straightness = async (finger: string) => {
      const [base, mid, tip] = [await avatarJoint(page, `RightHand${finger}1`), await avatarJoint(page, `RightHand${finger}2`), await avatarJoint(page, `RightHand${finger}3`)];
      return dist(base, tip) / (dist(base, mid) + dist(mid, tip)); // 1: straight
    };
    const s = Object.fromEntries(await Promise.all(["Index", "Middle", "Ring", "Pinky"].map(async (f) => [f, await straightness(f)] as const)));
    console.log(`${c.id} counting three, straightness: ${JSON.stringify(s)}`);
    for (const f of ["Index", "Middle", "Ring"]) expect(s[f]).toBeGreaterThan(0.93);
    expect(s.Pinky).toBeLessThan(0.85);
    await page.keyboard.press("Escape"); // the unit's card would cover the hand
    expect(await page.evaluate(() => window.__gesticulate?.lookAt("RightHandMiddle1", 60))).toBe(true);
    await page.waitForTimeout(400);
    shots.push(await page.locator("#viewport").screenshot());
    await contactSheet(page, shots, resolve(imagesDir, `character-${c.id}.png`));

    await page.goto("/?quality=high");
    await expect(page.locator("#sample-list")).toHaveAttribute("data-loaded", "true");
  }
  expect(errors).toEqual([]);
});
