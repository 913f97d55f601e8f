import { describe, expect, it } from "vitest";
import { followTake, parseProgress, SseParser, STAGES, stageStates } from "../src/progress";

describe("SseParser", () => {
  it("parses named events with JSON data", () => {
    const p = new SseParser();
    const evs = p.push('event: progress\ndata: {"status": "running", "stage": "transcribe", "fraction": 0.42}\n\nevent: done\ndata: {"id": "t_x"}\n\n');
    expect(evs).toEqual([
      { event: "progress", data: '{"status": "running", "stage": "transcribe", "fraction": 0.42}', id: null },
      { event: "done", data: '{"id": "t_x"}', id: null },
    ]);
  });

  it("reassembles events split at any byte, with CRLF, comments, ids and multi-line data", () => {
    const text = "\uFEFF: keep-alive\r\nid: 7\r\nevent: progress\r\ndata: line one\r\ndata:line two\r\n\r\ndata: plain\r\n\r\n";
    for (let cut = 0; cut <= text.length; cut++) {
      const p = new SseParser();
      const evs = [...p.push(text.slice(0, cut)), ...p.push(text.slice(cut))];
      expect(evs).toEqual([
        { event: "progress", data: "line one\nline two", id: "7" },
        { event: "message", data: "plain", id: "7" },
      ]);
    }
  });

  it("waits for the blank line and ignores events without data", () => {
    const p = new SseParser();
    expect(p.push("event: progress\ndata: {}")).toEqual([]);
    expect(p.push("\n")).toEqual([]);
    expect(p.push("\n")).toHaveLength(1);
    expect(p.push("event: ping\n\n")).toEqual([]);
  });
});

describe("progress data", () => {
  it("reads the API's progress events", () => {
    expect(parseProgress('{"status": "running", "stage": "generate", "fraction": 0.6, "stage_fraction": 0.25}')).toEqual({
      status: "running",
      stage: "generate",
      fraction: 0.6,
      stageFraction: 0.25,
    });
    expect(parseProgress('{"status": "running", "stage": "warp", "fraction": 1.7}')).toEqual({ status: "running", stage: null, fraction: 1, stageFraction: null });
    expect(parseProgress("not json")).toBeNull();
    expect(parseProgress('{"stage": "decode"}')).toBeNull();
    expect(parseProgress("null")).toBeNull();
  });

  it("marks stages before the running one done", () => {
    expect(STAGES).toEqual(["decode", "transcribe", "retrieve", "generate", "blend", "save"]);
    expect(stageStates("retrieve", false)).toEqual({ decode: "done", transcribe: "done", retrieve: "active", generate: "pending", blend: "pending", save: "pending" });
    expect(Object.values(stageStates(null, false))).toEqual(Array(6).fill("pending"));
    expect(Object.values(stageStates("decode", true))).toEqual(Array(6).fill("done"));
  });
});

describe("followTake", () => {
  const take = (status: string) => ({ id: "t_20261213_151500_ab12cd", status, progress: status === "done" ? 1 : 0.5, created: "2026-12-13T15:15:00Z" });

  /** A fetch that answers like the server: an event stream in small chunks, then GETs. */
  function server(stream: string, gets: unknown[]): typeof fetch {
    return (async (url: string | URL | Request) => {
      const u = String(url);
      if (u.endsWith("/events")) {
        const enc = new TextEncoder();
        const body = new ReadableStream<Uint8Array>({
          start(c) {
            for (let i = 0; i < stream.length; i += 7) c.enqueue(enc.encode(stream.slice(i, i + 7)));
            c.close();
          },
        });
        return new Response(body, { status: 200, headers: { "Content-Type": "text/event-stream" } });
      }
      return new Response(JSON.stringify(gets.shift()), { status: 200, headers: { "Content-Type": "application/json" } });
    }) as typeof fetch;
  }

  it("reports progress and resolves with the final take", async () => {
    const seen: number[] = [];
    const stream =
      'event: progress\ndata: {"status":"running","stage":"decode","fraction":0.1}\n\n' +
      'event: progress\ndata: {"status":"running","stage":"generate","fraction":0.7}\n\n' +
      `event: done\ndata: ${JSON.stringify(take("done"))}\n\n`;
    const final = await followTake("t_20261213_151500_ab12cd", { onProgress: (p) => seen.push(p.fraction) }, undefined, server(stream, []));
    expect(final.status).toBe("done");
    expect(seen).toEqual([0.1, 0.7]);
  });

  it("asks again when the stream ends early", async () => {
    const final = await followTake("t_20261213_151500_ab12cd", { onProgress: () => undefined }, undefined, server("", [take("done")]));
    expect(final.status).toBe("done");
  });

  it("turns an HTTP error into the server's message", async () => {
    const f = (async () => new Response(JSON.stringify({ detail: "no such take" }), { status: 404 })) as unknown as typeof fetch;
    await expect(followTake("t_20261213_151500_ab12cd", { onProgress: () => undefined }, undefined, f)).rejects.toThrow("no such take");
  });
});
