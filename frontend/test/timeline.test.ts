import { describe, expect, it } from "vitest";
import { assignLanes, followScroll, labelWidth, pxPerSecond, spanAt, takeSpans, tickStep, timeToX, xToTime, type Span } from "../src/timeline";

const span = (start: number, end: number, label = "w", kind: Span["kind"] = "word"): Span => ({ kind, start, end, label, title: label });

describe("timeline scale", () => {
  it("fills the view but keeps a minimum density", () => {
    expect(pxPerSecond(10, 1000)).toBe(100);
    expect(pxPerSecond(64, 1000)).toBe(90); // a long take scrolls instead of squeezing
    expect(pxPerSecond(0, 1000)).toBe(90);
    expect(pxPerSecond(2, 1000, 50)).toBe(500);
  });

  it("maps time to x and back, clamped to the take", () => {
    expect(timeToX(1.5, 100)).toBe(150);
    expect(xToTime(150, 100, 10)).toBe(1.5);
    expect(xToTime(-20, 100, 10)).toBe(0);
    expect(xToTime(5000, 100, 10)).toBe(10);
    for (const t of [0, 0.033, 1.234, 9.99]) expect(xToTime(timeToX(t, 87), 87, 10)).toBeCloseTo(t, 12);
  });

  it("picks readable tick steps", () => {
    expect(tickStep(200)).toBe(0.5);
    expect(tickStep(90)).toBe(1);
    expect(tickStep(30)).toBe(5);
    expect(tickStep(0.5)).toBe(120);
  });
});

describe("lanes", () => {
  it("keeps non-overlapping spans with short labels in one lane", () => {
    const placed = assignLanes([span(0, 1, "a"), span(1.2, 2, "b"), span(2.5, 3, "c")], 100, 2);
    expect(placed.map((p) => p.lane)).toEqual([0, 0, 0]);
    expect(placed.every((p) => !p.clipped)).toBe(true);
  });

  it("moves a span whose neighbour's label runs into it to the next lane", () => {
    // At 100 px/s, "longer-label" needs labelWidth px; the next word starts 20 px later.
    const long = "longer-label";
    expect(labelWidth(long)).toBeGreaterThan(30);
    const placed = assignLanes([span(0, 0.1, long), span(0.2, 0.3, "x"), span(0.4, 0.5, "y")], 100, 2);
    expect(placed.map((p) => p.lane)).toEqual([0, 1, 1]);
  });

  it("clips labels when every lane is taken, and keeps the input order", () => {
    const spans = [span(0.2, 0.3, "bbbbbbbb"), span(0, 0.1, "aaaaaaaa"), span(0.4, 0.5, "cccccccc")];
    const placed = assignLanes(spans, 100, 2);
    expect(placed.map((p) => p.label)).toEqual(["bbbbbbbb", "aaaaaaaa", "cccccccc"]);
    expect(placed[1]?.lane).toBe(0);
    expect(placed[0]?.lane).toBe(1);
    expect(placed[2]?.clipped).toBe(true);
  });

  it("puts overlapping gesture spans side by side", () => {
    const placed = assignLanes([span(0, 2, "g1", "gesture"), span(1.5, 3, "g2", "gesture")], 200, 2);
    expect(placed[0]?.lane).not.toBe(placed[1]?.lane);
  });
});

describe("lookup and scrolling", () => {
  const words = [span(0.1, 0.4), span(0.5, 0.9), span(1.0, 1.2), span(2, 2.5)];
  it("finds the word under a time", () => {
    expect(spanAt(words, 0)).toBe(-1);
    expect(spanAt(words, 0.1)).toBe(0);
    expect(spanAt(words, 0.45)).toBe(-1);
    expect(spanAt(words, 0.9)).toBe(-1); // end is exclusive
    expect(spanAt(words, 1.1)).toBe(2);
    expect(spanAt(words, 2.49)).toBe(3);
    expect(spanAt([], 1)).toBe(-1);
  });

  it("turns the page only when the playhead leaves the band", () => {
    expect(followScroll(300, 0, 1000, 5000)).toBe(0);
    expect(followScroll(900, 0, 1000, 5000)).toBe(750);
    expect(followScroll(100, 750, 1000, 5000)).toBe(0);
    expect(followScroll(4990, 0, 1000, 5000)).toBe(4000); // not past the end
    expect(followScroll(100, 0, 1000, 800)).toBe(0);
  });
});

describe("takeSpans", () => {
  it("turns words and segments into labelled spans", () => {
    const spans = takeSpans(
      [
        { word: "world", start: 0.6, end: 1 },
        { word: "hello", start: 0.1, end: 0.5 },
        { word: "", start: 1, end: 1 },
      ],
      [{ unit: "20_FINGERS_THREE", type: "FINGERS_THREE", start: 0.2, end: 1.4, score: 0.812, word: "three" }, { unit: "u2", start: 2, end: 3 }],
    );
    expect(spans.map((s) => [s.kind, s.label])).toEqual([
      ["word", "hello"],
      ["word", "world"],
      ["gesture", "fingers three"],
      ["gesture", "u2"],
    ]);
    expect(spans[2]?.title).toContain("20_FINGERS_THREE");
    expect(spans[2]?.title).toContain("score 0.81");
    expect(spans[2]?.title).toContain("“three”");
  });
});
