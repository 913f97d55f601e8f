import { describe, expect, it } from "vitest";
import { MotionFormatError, parseMotion, parseMotionText } from "../src/motionJson";
import { canonicalSkeleton as sk } from "../src/skeleton";
import { axisAngle, motionDoc } from "./helpers";

const J = sk.joints.length;

function expectError(doc: unknown, path: string, text: RegExp): void {
  let err: unknown;
  try {
    parseMotion(doc, sk);
  } catch (e) {
    err = e;
  }
  expect(err).toBeInstanceOf(MotionFormatError);
  expect((err as MotionFormatError).path).toBe(path);
  expect((err as Error).message).toMatch(text);
}

describe("parseMotion: good input", () => {
  it("reads frames into flat arrays in skeleton order", () => {
    const doc = motionDoc(
      3,
      (t, joint) => (joint === "LeftArm" ? axisAngle([0, 0, 1], 0.1 * t) : [0, 0, 0, 1]),
      (t) => [t, 95 + t, 0 - t],
    );
    const m = parseMotion(doc, sk);
    expect(m.numFrames).toBe(3);
    expect(m.numJoints).toBe(J);
    expect(m.fps).toBe(30);
    expect(m.duration).toBeCloseTo(2 / 30, 12);
    expect(Array.from(m.root)).toEqual([0, 95, 0, 1, 96, -1, 2, 97, -2]);
    const arm = sk.index.get("LeftArm") as number;
    const o = (2 * J + arm) * 4;
    expect(m.rotations[o + 2]).toBeCloseTo(Math.sin(0.1), 6);
    expect(m.rotations[o + 3]).toBeCloseTo(Math.cos(0.1), 6);
    expect(m.words).toEqual([]);
    expect(m.segments).toEqual([]);
    expect(m.gamma).toBeNull();
  });

  it("maps a subset of joints in any order, leaving the rest at identity", () => {
    const doc = {
      format: "gesticulate-motion",
      version: 1,
      fps: 60,
      skeleton: "gesticulate-canonical",
      joints: ["RightHand", "Hips"],
      frames: [{ root: [1, 2, 3], q: [axisAngle([1, 0, 0], 1), [0, 0, 0, 1]] }],
    };
    const m = parseMotion(doc, sk);
    const rh = sk.index.get("RightHand") as number;
    expect(m.rotations[rh * 4]).toBeCloseTo(Math.sin(0.5), 6);
    const spine = sk.index.get("Spine") as number;
    expect(Array.from(m.rotations.subarray(spine * 4, spine * 4 + 4))).toEqual([0, 0, 0, 1]);
    expect(m.duration).toBe(0);
  });

  it("normalises quaternions and keeps each track on one hemisphere", () => {
    const doc = motionDoc(2, (t) => (t === 0 ? [0, 0, 0, 2] : [0, 0, -0.1, -1]));
    const m = parseMotion(doc, sk);
    expect(m.rotations[3]).toBeCloseTo(1, 6);
    const o = J * 4;
    expect(m.rotations[o + 3]).toBeGreaterThan(0); // flipped to agree with frame 0
    expect(Math.hypot(...Array.from(m.rotations.subarray(o, o + 4)))).toBeCloseTo(1, 6);
  });

  it("keeps words, segments, gamma and meta", () => {
    const doc = {
      ...motionDoc(2),
      words: [{ word: "hello", start: 0, end: 0.4 }],
      segments: [{ unit: "u1", type: "beat", start: 0, end: 1, score: 0.5 }],
      gamma: 0.7,
      meta: { source: "bandai" },
    };
    const m = parseMotion(doc, sk);
    expect(m.words).toEqual([{ word: "hello", start: 0, end: 0.4 }]);
    expect(m.segments).toEqual([{ unit: "u1", type: "beat", start: 0, end: 1, score: 0.5 }]);
    expect(m.gamma).toBe(0.7);
    expect(m.meta).toEqual({ source: "bandai" });
  });

  it("parses JSON text", () => {
    expect(parseMotionText(JSON.stringify(motionDoc(4)), sk).numFrames).toBe(4);
  });
});

describe("parseMotion: bad input", () => {
  it("rejects non-objects and wrong format/version", () => {
    expectError(null, "", /JSON object/);
    expectError([], "", /JSON object/);
    expectError({ ...motionDoc(1), format: "bvh" }, "format", /gesticulate-motion/);
    expectError({ ...motionDoc(1), version: 2 }, "version", /unsupported version 2/);
  });

  it("rejects a bad fps or skeleton name", () => {
    expectError({ ...motionDoc(1), fps: 0 }, "fps", /positive/);
    expectError({ ...motionDoc(1), fps: "30" }, "fps", /positive/);
    expectError({ ...motionDoc(1), skeleton: 3 }, "skeleton", /name/);
  });

  it("rejects missing, duplicate or unknown joints", () => {
    expectError({ ...motionDoc(1), joints: [] }, "joints", /non-empty/);
    expectError({ ...motionDoc(1), joints: ["Hips", "Hips"] }, "joints[1]", /duplicate/);
    const doc = motionDoc(1);
    const joints = [...(doc.joints as string[])];
    joints[3] = "mixamorig:Spine2";
    expectError({ ...doc, joints }, "joints[3]", /unknown joint "mixamorig:Spine2"/);
  });

  it("rejects empty or malformed frames, pointing at the bad value", () => {
    expectError({ ...motionDoc(1), frames: [] }, "frames", /non-empty/);
    const doc = motionDoc(3);
    const frames = doc.frames as { root: unknown; q: unknown[] }[];
    const f1 = frames[1] as { root: unknown; q: unknown[] };
    f1.root = [0, 1];
    expectError(doc, "frames[1].root", /3 numbers/);
    f1.root = [0, 1, Number.NaN];
    expectError(doc, "frames[1].root[2]", /finite/);
    f1.root = [0, 1, 2];
    f1.q = f1.q.slice(1);
    expectError(doc, "frames[1].q", new RegExp(`expected ${J} quaternions`));
    f1.q = [[0, 0, 0], ...f1.q];
    expectError(doc, "frames[1].q[0]", /4 numbers/);
    f1.q[0] = [0, 0, 0, 0];
    expectError(doc, "frames[1].q[0]", /zero-length/);
    f1.q[0] = [0, 0, 0, 1];
    (frames as unknown[])[2] = "frame";
    expectError(doc, "frames[2]", /root, q/);
  });

  it("rejects malformed words and segments", () => {
    expectError({ ...motionDoc(1), words: [{ word: "hi", start: 0 }] }, "words[0]", /word/);
    expectError({ ...motionDoc(1), segments: {} }, "segments", /array/);
    expectError({ ...motionDoc(1), gamma: "high" }, "gamma", /number or null/);
  });

  it("reports JSON syntax errors", () => {
    expect(() => parseMotionText("{nope", sk)).toThrow(MotionFormatError);
    expect(() => parseMotionText("{nope", sk)).toThrow(/not valid JSON/);
  });
});
