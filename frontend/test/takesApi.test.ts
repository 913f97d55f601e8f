import { describe, expect, it } from "vitest";
import { ApiError } from "../src/api";
import { createTake, parseTake, parseTakeList, takeForm, takeUrl } from "../src/takesApi";

const raw = {
  id: "t_20261213_151500_ab12cd",
  status: "done",
  stage: "save",
  progress: 1,
  error: null,
  created: "2026-12-13T15:15:00Z",
  finished: "2026-12-13T15:15:09Z",
  filename: "speech.webm",
  duration: 12.34,
  frames: 371,
  fps: 30,
  style: "excited",
  transcript: null,
  gamma_requested: null,
  gamma: 0.31,
  inverted_prompt: "calm",
  seed: 0,
  words: 25,
  segments: 2,
  timings: { decode: 0.05 },
};

describe("take objects", () => {
  it("parses the API's take", () => {
    const t = parseTake(raw);
    expect(t).toMatchObject({ id: raw.id, status: "done", gamma: 0.31, gammaRequested: null, invertedPrompt: "calm", frames: 371, duration: 12.34, words: 25 });
  });

  it("rejects bad ids and statuses, and tolerates missing fields", () => {
    expect(parseTake({ ...raw, id: "../etc" })).toBeNull();
    expect(parseTake({ ...raw, id: "t_A" })).toBeNull();
    expect(parseTake({ ...raw, status: "exploded" })).toBeNull();
    expect(parseTake(null)).toBeNull();
    const t = parseTake({ id: raw.id, status: "running", progress: 7 });
    expect(t).toMatchObject({ progress: 1, gamma: null, duration: null, style: "", filename: "speech", fps: 30 });
  });

  it("keeps the well-formed takes of a list", () => {
    expect(parseTakeList({ takes: [raw, { id: "bad" }, { ...raw, id: "t_20261213_151400_zz99zz" }] }).map((t) => t.id)).toEqual([raw.id, "t_20261213_151400_zz99zz"]);
    expect(() => parseTakeList([raw])).toThrow(ApiError);
  });
});

describe("POST /api/takes", () => {
  it("builds the multipart form, leaving empty fields out and clamping gamma", () => {
    const f = takeForm({ audio: new Blob(["x"]), filename: "a.wav", style: "  happy ", transcript: " ", gamma: 3, seed: 4.7 });
    expect((f.get("audio") as File).name).toBe("a.wav");
    expect(f.get("style")).toBe("happy");
    expect(f.has("transcript")).toBe(false);
    expect(f.get("gamma")).toBe("1");
    expect(f.get("seed")).toBe("4");
    const auto = takeForm({ audio: new Blob(["x"]), filename: "a.wav", gamma: null });
    expect(auto.has("gamma")).toBe(false);
    expect(auto.has("style")).toBe(false);
  });

  it("reports the server's message, with Retry-After on 503", async () => {
    const answer = (status: number, body: unknown, headers: Record<string, string> = {}) =>
      (async () => new Response(JSON.stringify(body), { status, headers })) as unknown as typeof fetch;
    await expect(createTake({ audio: new Blob(["x"]), filename: "a.txt" }, answer(415, { detail: "not audio" }))).rejects.toThrow("not audio");
    await expect(createTake({ audio: new Blob(["x"]), filename: "a.wav" }, answer(503, { detail: "busy" }, { "Retry-After": "12" }))).rejects.toThrow("busy (try again in 12 s)");
    const t = await createTake({ audio: new Blob(["x"]), filename: "a.wav" }, answer(202, { ...raw, status: "queued" }));
    expect(t.status).toBe("queued");
  });

  it("escapes ids in URLs", () => {
    expect(takeUrl("t_abc123", "/bvh")).toBe("/api/takes/t_abc123/bvh");
    expect(takeUrl("a/b")).toBe("/api/takes/a%2Fb");
  });
});
