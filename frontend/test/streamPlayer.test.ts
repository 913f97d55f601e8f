import { describe, expect, it } from "vitest";
import { canonicalSkeleton } from "../src/skeleton";
import { GrowingMotion, LOW_WATER_S, mustWait, parsePiece, RESUME_S } from "../src/streamPlayer";
import { frameBlend, samplePose } from "../src/player";

const J = canonicalSkeleton.joints.length;

/** A piece of `n` frames from `start`: frame f has root x = f and the first joint turned by f degrees about Y. */
function piece(index: number, start: number, n: number, total: number): string {
  const frames = Array.from({ length: n }, (_, k) => {
    const f = start + k;
    const a = (f * Math.PI) / 360;
    const q = canonicalSkeleton.joints.map((_, j) => (j === 0 ? [0, Math.sin(a), 0, Math.cos(a)] : [0, 0, 0, 1]));
    return { root: [f, 90, 0], q };
  });
  return JSON.stringify({ index, start, total, fps: 30, joints: canonicalSkeleton.joints.map((j) => j.name), frames, words: [{ word: "hi", start: 0, end: 0.2 }], segments: [] });
}

describe("parsePiece", () => {
  it("reads a piece event and refuses what the API does not send", () => {
    const p = parsePiece(piece(0, 0, 3, 10));
    expect(p).not.toBeNull();
    expect(p?.start).toBe(0);
    expect(p?.total).toBe(10);
    expect(p?.frames).toHaveLength(3);
    expect(parsePiece("not json")).toBeNull();
    expect(parsePiece(JSON.stringify({ index: 0, start: 0, total: 2, fps: 30, joints: [], frames: [{}, {}, {}] }))).toBeNull();
    expect(parsePiece(JSON.stringify({ index: -1, start: 0, total: 2, fps: 30, joints: [], frames: [{}] }))).toBeNull();
  });
});

describe("GrowingMotion", () => {
  it("fills in order, shows only frames that arrived, and keeps the whole take's duration", () => {
    const m = new GrowingMotion(10, 30);
    expect(m.duration).toBeCloseTo(9 / 30);
    expect(m.add(parsePiece(piece(1, 4, 3, 10))!)).toBe(false); // not the next piece
    expect(m.add(parsePiece(piece(0, 0, 4, 10))!)).toBe(true);
    expect(m.arrived).toBe(4);
    expect(m.numFrames).toBe(4);
    expect(m.words).toEqual([{ word: "hi", start: 0, end: 0.2 }]);
    // Past what arrived, the pose is the last frame that did (never an unfilled one).
    expect(frameBlend(8 / 30, m.fps, m.numFrames).i0).toBe(3);
    const root = new Float32Array(3), quats = new Float32Array(J * 4);
    samplePose(m, 8 / 30, root, quats);
    expect(root[0]).toBeCloseTo(3);
    expect(Number.isFinite(quats[3] as number)).toBe(true);
    expect(m.add(parsePiece(piece(1, 4, 6, 10))!)).toBe(true);
    expect(m.complete).toBe(true);
    samplePose(m, 8 / 30, root, quats);
    expect(root[0]).toBeCloseTo(8);
  });
});

describe("mustWait", () => {
  it("waits near the edge of what arrived, resumes with a buffer, never once complete", () => {
    const fps = 30, total = 300, arrived = 90; // 3 s of 10 s
    expect(mustWait(0, arrived, total, fps, false)).toBe(false);
    expect(mustWait(3 - LOW_WATER_S - 0.01, arrived, total, fps, false)).toBe(false);
    expect(mustWait(3 - LOW_WATER_S + 0.01, arrived, total, fps, false)).toBe(true);
    // Waiting: only once RESUME_S are ahead.
    expect(mustWait(3 - RESUME_S + 0.05, arrived, total, fps, true)).toBe(true);
    expect(mustWait(3 - RESUME_S - 0.05, arrived, total, fps, true)).toBe(false);
    // A seek past what arrived waits; a complete take never does.
    expect(mustWait(7, arrived, total, fps, false)).toBe(true);
    expect(mustWait(9.9, total, total, fps, true)).toBe(false);
  });
});
