import { describe, expect, it } from "vitest";
import { activity, calmestWindow, framePositions, idleLoop, slowDrift } from "../src/idle";
import { Mannequin } from "../src/mannequin";
import { parseMotion } from "../src/motionJson";
import { canonicalSkeleton as sk } from "../src/skeleton";
import { axisAngle, motionDoc } from "./helpers";

/** 20 s: busy arm swings, with a calm stretch (slow sway, breathing) from 8 s to 17 s. */
function capture() {
  const calm = (t: number) => t >= 240 && t < 510;
  return parseMotion(
    motionDoc(
      600,
      (t, name) => {
        const amp = calm(t) ? 0.03 : 0.8;
        if (name === "LeftArm" || name === "RightForeArm") return axisAngle([0, 0, 1], -1.1 + amp * Math.sin(t / 4));
        if (name === "RightArm") return axisAngle([0, 0, 1], 1.1 + amp * Math.cos(t / 5));
        if (name === "Spine1") return axisAngle([1, 0, 0], 0.02 * Math.sin(t / 20)); // breathing
        return [0, 0, 0, 1];
      },
      (t) => [2 * Math.sin(t / 60) + 0.01 * t, 95 + 0.2 * Math.sin(t / 20), 0],
    ),
    sk,
  );
}

describe("idle loop", () => {
  it("forward kinematics agrees with the mannequin's", () => {
    const m = capture();
    const pos = framePositions(m, sk);
    const man = new Mannequin(sk);
    const f = 77;
    man.setPose(m.root.subarray(f * 3, f * 3 + 3), m.rotations.subarray(f * m.numJoints * 4, (f + 1) * m.numJoints * 4));
    for (const name of ["LeftHand", "RightHand", "Head", "LeftFoot"]) {
      const j = sk.index.get(name) as number;
      const want = man.jointWorldPosition(name) as [number, number, number];
      const o = (f * m.numJoints + j) * 3;
      expect(Math.hypot((pos[o] as number) - want[0], (pos[o + 1] as number) - want[1], (pos[o + 2] as number) - want[2])).toBeLessThan(1e-3);
    }
  });

  it("is cut from the calmest stretch", () => {
    const m = capture();
    const start = calmestWindow(activity(m, sk), 240, 45);
    expect(start).toBeGreaterThanOrEqual(240);
    expect(start + 240 + 45).toBeLessThanOrEqual(510 + 45);
  });

  it("wraps round without a visible seam and stands where the body stands", () => {
    const m = capture();
    const loop = idleLoop(m, sk, 8, 1.5);
    expect(loop.numFrames).toBe(241);
    expect(loop.duration).toBeCloseTo(8, 9);
    const act = activity(loop, sk);
    const steps = [...act.slice(1)].sort((a, b) => a - b);
    const median = steps[Math.floor(steps.length / 2)] as number;
    // The wrap (last real frame -> frame 0, i.e. the closing copy) is a step like any other.
    expect(act[loop.numFrames - 1]).toBeLessThan(3 * median + 0.05);
    // (A plain cut would jump: the root drifts ~3 cm over the stretch.) The drift over the floor is taken out.
    let cx = 0;
    for (let k = 0; k < 240; k++) cx += (loop.root[k * 3] as number) / 240;
    expect(Math.abs(cx)).toBeLessThan(0.05);
    expect(loop.root[1]).toBeGreaterThan(90);
  });

  it("shortens the loop to a short capture", () => {
    const m = parseMotion(motionDoc(10), sk);
    expect(idleLoop(m, sk, 8, 1.5).numFrames).toBeLessThanOrEqual(10);
  });
});

describe("slow drift", () => {
  it("keeps the sway and drops the gestures", () => {
    const m = capture();
    const slow = slowDrift(m);
    const busy = (x: typeof m, a: number, b: number) => activity(x, sk).slice(a, b).reduce((s, v) => s + v, 0);
    // In the busy part (arm swings of ~4 frames' period) the wrists nearly stop ...
    expect(busy(slow, 30, 200)).toBeLessThan(0.2 * busy(m, 30, 200));
    // ... while the slow root sway (period ~6 s) is kept.
    const j = 0;
    expect(Math.abs((slow.root[300 * 3 + j] as number) - (m.root[300 * 3 + j] as number))).toBeLessThan(0.2);
    for (let k = 0; k < slow.rotations.length; k += 4) {
      expect(Math.hypot(slow.rotations[k] as number, slow.rotations[k + 1] as number, slow.rotations[k + 2] as number, slow.rotations[k + 3] as number)).toBeCloseTo(1, 5);
    }
  });
});
