import { describe, expect, it } from "vitest";
import { CaptureClock, dueFrame, isLate, pickFrame } from "../src/liveSchedule";

describe("CaptureClock", () => {
  it("maps samples to the least-delayed arrival, not the jittered ones", () => {
    const c = new CaptureClock(16000);
    expect(c.started).toBe(false);
    // 40 ms blocks captured from page time 1000 ms; the main thread adds 0-30 ms of delay.
    const jitter = [12, 0, 30, 5, 18, 2, 25];
    jitter.forEach((j, b) => c.add((b + 1) * 640, 1000 + (b + 1) * 40 + j));
    expect(c.started).toBe(true);
    expect(c.captureTime(0)).toBeCloseTo(1000, 6);
    expect(c.captureTime(16000)).toBeCloseTo(2000, 6);
    expect(c.sessionTime(1500)).toBeCloseTo(0.5, 6);
  });

  it("follows drift: stamps older than its window are forgotten", () => {
    const c = new CaptureClock(16000, 1000);
    c.add(640, 1000); // an early outlier
    for (let b = 2; b <= 60; b++) c.add(b * 640, 1000 + b * 40 + 10);
    expect(c.captureTime(0)).toBeCloseTo(1010, 6);
  });
});

describe("dueFrame", () => {
  it("is the frame captured `delay` seconds ago", () => {
    const c = new CaptureClock(16000);
    c.add(16000, 2000); // sample 0 at 1000 ms
    expect(dueFrame(c, 1000 + 1500, 1, 30)).toBeCloseTo(15, 6); // 1.5 s captured, 1 s behind: 0.5 s = frame 15
    expect(dueFrame(c, 1500, 1, 30)).toBeLessThan(0);
  });
});

describe("pickFrame", () => {
  const have = (...ks: number[]) => (k: number) => ks.includes(k);

  it("blends the due frame towards the next one when both are here", () => {
    expect(pickFrame(10.25, have(10, 11), 0)).toEqual({ frame: 10, next: 11, alpha: 0.25, held: false });
    expect(pickFrame(10.25, have(10), 0)).toEqual({ frame: 10, next: 10, alpha: 0, held: false });
  });

  it("holds the newest earlier frame when the due one has not come, never a future one", () => {
    expect(pickFrame(10.5, have(7, 8, 12), 0)).toEqual({ frame: 8, next: 8, alpha: 0, held: true });
    expect(pickFrame(10.5, have(8), 9)).toBeNull(); // older than what was already shown
    expect(pickFrame(10.5, have(12, 13), 0)).toBeNull();
  });

  it("shows nothing before the first frame is due", () => {
    expect(pickFrame(-3, have(0, 1), 0)).toBeNull();
    expect(pickFrame(Number.NEGATIVE_INFINITY, have(0), 0)).toBeNull();
  });
});

describe("isLate", () => {
  it("is late once the frame's slot on screen is over", () => {
    expect(isLate(10, 10.9)).toBe(false);
    expect(isLate(10, 11)).toBe(true);
    expect(isLate(12, 11.5)).toBe(false);
  });
});
