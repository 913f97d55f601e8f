/**
 * Cross-check of the backend's BVH export with three.js: load the canonical BVH fixture
 * with three's BVHLoader, pose it through an AnimationMixer and compare world joint
 * positions with the backend's own forward kinematics (positions.json beside the BVH).
 *
 * The fixtures are written by the Python test suite (build/fixtures/); this test fails,
 * rather than skips, when they are missing. GESTICULATE_BVH_FIXTURE overrides the BVH path.
 */
import { existsSync, readFileSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { AnimationMixer, LoopOnce, Vector3, type Bone } from "three";
import { BVHLoader } from "three/examples/jsm/loaders/BVHLoader.js";
import { describe, expect, it } from "vitest";

const frontendDir = resolve(dirname(fileURLToPath(import.meta.url)), "..");
const bvhPath = process.env.GESTICULATE_BVH_FIXTURE
  ? resolve(process.env.GESTICULATE_BVH_FIXTURE)
  : resolve(frontendDir, "../build/fixtures/canonical.bvh");
const positionsPath = join(dirname(bvhPath), "positions.json");

/** Largest allowed distance between three.js and backend joint positions, cm. */
const TOLERANCE_CM = 0.01;

interface PositionsFixture {
  frames: number[];
  joints: string[];
  positions: [number, number, number][][];
}

function readFixture(path: string): string {
  if (!existsSync(path)) {
    throw new Error(
      `BVH fixture missing: ${path}\n` +
        "It is written by the Python test suite (run it first, e.g. `make test`), " +
        "or point GESTICULATE_BVH_FIXTURE at a canonical .bvh with positions.json beside it.",
    );
  }
  return readFileSync(path, "utf8");
}

describe("BVH export played by three.js BVHLoader", () => {
  it("matches the backend's forward kinematics at the listed frames", () => {
    const bvhText = readFixture(bvhPath);
    const fixture = JSON.parse(readFixture(positionsPath)) as PositionsFixture;
    expect(fixture.frames.length).toBeGreaterThan(0);
    expect(fixture.positions.length).toBe(fixture.frames.length);

    const { skeleton, clip } = new BVHLoader().parse(bvhText);
    const root = skeleton.bones[0] as Bone;
    const byName = new Map(skeleton.bones.filter((b) => b.name !== "ENDSITE").map((b) => [b.name, b]));
    const missing = fixture.joints.filter((n) => !byName.has(n));
    expect(missing, "joints of positions.json missing from the BVH").toEqual([]);

    const times = clip.tracks[0]?.times;
    expect(times, "the BVH has no animation").toBeDefined();
    const mixer = new AnimationMixer(root);
    const action = mixer.clipAction(clip);
    action.setLoop(LoopOnce, 1);
    action.clampWhenFinished = true; // so the last frame isn't wrapped back to the first

    const p = new Vector3();
    const errors: string[] = [];
    let worst = 0;
    fixture.frames.forEach((frame, k) => {
      const time = times?.[frame];
      expect(time, `frame ${frame} is past the BVH's ${times?.length ?? 0} frames`).toBeDefined();
      action.reset().play();
      mixer.setTime(time as number);
      root.updateMatrixWorld(true);
      fixture.joints.forEach((name, j) => {
        const want = fixture.positions[k]?.[j];
        if (!want) throw new Error(`positions.json: no position for ${name} at frame ${frame}`);
        (byName.get(name) as Bone).getWorldPosition(p);
        const d = Math.hypot(p.x - want[0], p.y - want[1], p.z - want[2]);
        worst = Math.max(worst, d);
        if (d > TOLERANCE_CM && errors.length < 10) {
          errors.push(`frame ${frame} ${name}: three.js [${p.toArray().map((v) => v.toFixed(3))}] vs backend [${want.map((v) => v.toFixed(3))}] (${d.toFixed(3)} cm)`);
        }
      });
    });
    expect(errors, `worst error ${worst.toFixed(4)} cm`).toEqual([]);
  });
});
