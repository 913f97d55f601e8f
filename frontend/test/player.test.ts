import { describe, expect, it } from "vitest";
import { parseMotion } from "../src/motionJson";
import { advanceTime, clampTime, frameBlend, frameIndex, Player, samplePose, slerpFlat } from "../src/player";
import { canonicalSkeleton as sk } from "../src/skeleton";
import { axisAngle, motionDoc } from "./helpers";

describe("time -> frame maths", () => {
  it("clamps time to [0, (n - 1) / fps]", () => {
    expect(clampTime(-1, 30, 31)).toBe(0);
    expect(clampTime(Number.NaN, 30, 31)).toBe(0);
    expect(clampTime(0.5, 30, 31)).toBe(0.5);
    expect(clampTime(2, 30, 31)).toBe(1);
    expect(clampTime(2, 30, 1)).toBe(0);
  });

  it("finds the frames around a time and the blend weight", () => {
    expect(frameBlend(0, 30, 10)).toEqual({ i0: 0, i1: 1, alpha: 0 });
    const b = frameBlend(1.5 / 30, 30, 10);
    expect(b.i0).toBe(1);
    expect(b.i1).toBe(2);
    expect(b.alpha).toBeCloseTo(0.5, 9);
    expect(frameBlend(9 / 30, 30, 10)).toEqual({ i0: 9, i1: 9, alpha: 0 });
    expect(frameBlend(100, 30, 10)).toEqual({ i0: 9, i1: 9, alpha: 0 });
    expect(frameBlend(0.3, 30, 1)).toEqual({ i0: 0, i1: 0, alpha: 0 });
  });

  it("maps frame / fps back to the same frame despite float error", () => {
    for (const fps of [24, 30, 60, 120]) {
      for (let i = 0; i < 200; i++) expect(frameIndex(i / fps, fps, 200)).toBe(i);
    }
    expect(frameIndex(0.1, 30, 200)).toBe(3); // 0.1 * 30 = 3.0000000000000004
  });

  it("advances, loops and clamps", () => {
    expect(advanceTime(0.5, 0.25, 1, true)).toEqual({ time: 0.75, ended: false });
    const wrapped = advanceTime(0.9, 0.25, 1, true);
    expect(wrapped.time).toBeCloseTo(0.15, 12);
    expect(wrapped.ended).toBe(false);
    expect(advanceTime(0.9, 0.25, 1, false)).toEqual({ time: 1, ended: true });
    expect(advanceTime(0.1, -0.25, 1, false)).toEqual({ time: 0, ended: true });
    expect(advanceTime(0.1, -0.25, 1, true).time).toBeCloseTo(0.85, 12);
  });
});

describe("slerp", () => {
  it("interpolates along the arc and takes the short way", () => {
    const a = new Float32Array(axisAngle([0, 1, 0], 0));
    const b = new Float32Array(axisAngle([0, 1, 0], 1));
    const out = new Float32Array(4);
    slerpFlat(out, 0, a, 0, b, 0, 0.25);
    const want = axisAngle([0, 1, 0], 0.25);
    want.forEach((v, k) => expect(out[k]).toBeCloseTo(v, 6));
    const negB = new Float32Array(Array.from(b, (v) => -v));
    slerpFlat(out, 0, a, 0, negB, 0, 0.25);
    want.forEach((v, k) => expect(out[k]).toBeCloseTo(v, 6));
  });
});

describe("samplePose and Player", () => {
  const doc = motionDoc(
    31,
    (t, joint) => (joint === "RightForeArm" ? axisAngle([0, 1, 0], t * 0.05) : [0, 0, 0, 1]),
    (t) => [t * 2, 95, 0],
  );
  const motion = parseMotion(doc, sk);
  const fa = sk.index.get("RightForeArm") as number;

  it("samples between frames with lerp (root) and slerp (joints)", () => {
    const root = new Float32Array(3);
    const quats = new Float32Array(motion.numJoints * 4);
    samplePose(motion, 2.5 / 30, root, quats);
    expect(root[0]).toBeCloseTo(5, 5);
    const want = axisAngle([0, 1, 0], 2.5 * 0.05);
    want.forEach((v, k) => expect(quats[fa * 4 + k]).toBeCloseTo(v, 5));
  });

  it("plays, pauses, seeks and steps", () => {
    const poses: number[] = [];
    const player = new Player({ setPose: (root) => poses.push(root[0] as number) });
    expect(player.state).toMatchObject({ numFrames: 0, playing: false });
    player.load(motion);
    expect(player.state).toMatchObject({ time: 0, frame: 0, playing: true, numFrames: 31, duration: 1 });
    player.tick(0.5);
    expect(player.state.frame).toBe(15);
    expect(poses.at(-1)).toBeCloseTo(30, 4);
    player.speed = 2;
    player.tick(0.2);
    expect(player.state.time).toBeCloseTo(0.9, 9);
    player.tick(0.2); // loops
    expect(player.state.time).toBeCloseTo(0.3, 9);
    player.toggle();
    expect(player.state.playing).toBe(false);
    player.tick(0.2);
    expect(player.state.time).toBeCloseTo(0.3, 9);
    player.step(1);
    expect(player.state.frame).toBe(10);
    expect(player.state.time).toBeCloseTo(10 / 30, 12);
    player.step(-100);
    expect(player.state.frame).toBe(0);
    player.seek(5);
    expect(player.state).toMatchObject({ time: 1, frame: 30 });
    player.loop = false;
    player.play();
    expect(player.state.time).toBe(0); // restarts when at the end without looping
    player.tick(2);
    expect(player.state).toMatchObject({ time: 1, playing: false });
  });
});
