import { describe, expect, it } from "vitest";
import { formatCreated, mergeTake, takeSummary } from "../src/history";
import { IdleTimer, kioskOptions } from "../src/kiosk";
import { AUDIO_CONSTRAINTS, pickMimeType, recordingName, rmsLevel } from "../src/recorder";
import { parseTake, type Take } from "../src/takesApi";
import { classifyFile, uploadProblem } from "../src/upload";

describe("recorder", () => {
  it("asks for the raw microphone", () => {
    expect(AUDIO_CONSTRAINTS).toMatchObject({ echoCancellation: false, noiseSuppression: false, autoGainControl: false });
  });

  it("picks the first container the browser writes", () => {
    expect(pickMimeType((t) => t.startsWith("audio/webm"))).toBe("audio/webm;codecs=opus");
    expect(pickMimeType((t) => t === "audio/mp4")).toBe("audio/mp4");
    expect(pickMimeType(() => false)).toBe("");
    const when = new Date("2026-12-13T15:15:09Z");
    expect(recordingName("audio/webm;codecs=opus", when)).toBe("recording-20261213-151509.webm");
    expect(recordingName("audio/ogg", when)).toMatch(/\.ogg$/);
    expect(recordingName("audio/mp4", when)).toMatch(/\.m4a$/);
  });

  it("measures the level", () => {
    expect(rmsLevel(new Uint8Array(64).fill(128))).toBe(0);
    expect(rmsLevel(Uint8Array.from({ length: 64 }, (_, i) => (i % 2 ? 0 : 255)))).toBeGreaterThan(0.95);
    expect(rmsLevel(new Uint8Array(0))).toBe(0);
  });
});

describe("files", () => {
  it("routes a file by what it is", () => {
    expect(classifyFile("a.WAV", "")).toBe("audio");
    expect(classifyFile("rec", "audio/webm")).toBe("audio");
    expect(classifyFile("clip.webm", "video/webm")).toBe("audio");
    expect(classifyFile("x.bvh", "")).toBe("bvh");
    expect(classifyFile("x.json", "application/json")).toBe("motion-json");
    expect(classifyFile("me.glb", "model/gltf-binary")).toBe("avatar");
    expect(classifyFile("notes.txt", "text/plain")).toBe("unknown");
    expect(uploadProblem({ name: "a.wav", size: 0, type: "" })).toMatch(/empty/);
    expect(uploadProblem({ name: "notes.txt", size: 3, type: "text/plain" })).toMatch(/not an audio file/);
    expect(uploadProblem({ name: "a.flac", size: 3, type: "" })).toBeNull();
  });
});

describe("kiosk", () => {
  it("reads its URL options", () => {
    expect(kioskOptions("")).toMatchObject({ enabled: false });
    expect(kioskOptions("?kiosk=1")).toMatchObject({ enabled: true, idleSeconds: 45, maxRecordSeconds: 20, style: "" });
    expect(kioskOptions("?kiosk=0").enabled).toBe(false);
    expect(kioskOptions("?kiosk=1&idle=5&max=8&style=happy")).toMatchObject({ idleSeconds: 5, maxRecordSeconds: 8, style: "happy" });
    expect(kioskOptions("?kiosk&idle=-3").idleSeconds).toBe(45);
  });

  it("resets only after the idle time without input, and only while armed", () => {
    let now = 0;
    const idle = new IdleTimer(5000, () => now);
    now = 10_000;
    expect(idle.due()).toBe(false); // not armed
    idle.arm();
    now += 4000;
    expect(idle.due()).toBe(false);
    idle.poke();
    now += 4000;
    expect(idle.due()).toBe(false);
    expect(idle.remaining()).toBeCloseTo(1, 9);
    now += 1000;
    expect(idle.due()).toBe(true);
    idle.disarm();
    expect(idle.due()).toBe(false);
    expect(idle.remaining()).toBe(Infinity);
  });
});

describe("history", () => {
  const take = (id: string, created: string, extra: Record<string, unknown> = {}): Take =>
    parseTake({ id, status: "done", created, ...extra }) as Take;

  it("merges a take into a newest-first list", () => {
    const a = take("t_aaaaaa", "2026-12-13T10:00:00Z");
    const b = take("t_bbbbbb", "2026-12-13T11:00:00Z");
    const c = take("t_cccccc", "2026-12-13T12:00:00Z");
    expect(mergeTake([c, a], b).map((t) => t.id)).toEqual(["t_cccccc", "t_bbbbbb", "t_aaaaaa"]);
    expect(mergeTake([c, b], a).map((t) => t.id)).toEqual(["t_cccccc", "t_bbbbbb", "t_aaaaaa"]);
    const updated = take("t_bbbbbb", "2026-12-13T11:00:00Z", { gamma: 0.5 });
    const merged = mergeTake([c, b, a], updated);
    expect(merged).toHaveLength(3);
    expect(merged[1]?.gamma).toBe(0.5);
  });

  it("summarises a take", () => {
    expect(takeSummary(take("t_aaaaaa", "", { duration: 12.3, style: "happy", gamma: 0.31 }))).toBe("0:12.3 · “happy” · γ 0.31");
    expect(takeSummary(parseTake({ id: "t_aaaaaa", status: "running", stage: "generate", progress: 0.6 }) as Take)).toBe("generate 60%");
    expect(takeSummary(parseTake({ id: "t_aaaaaa", status: "failed" }) as Take)).toBe("failed");
    expect(formatCreated("nonsense")).toBe("");
    expect(formatCreated("2026-12-13T15:15:00Z", "en-GB")).toMatch(/13 Dec/);
  });
});
