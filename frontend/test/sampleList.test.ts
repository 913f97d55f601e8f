import { describe, expect, it } from "vitest";
import { ApiError, fetchSamples, importBvh, parseSampleList, type SampleInfo } from "../src/api";
import { filterSamples, formatTime, groupBySource } from "../src/sampleList";

const s = (id: string, source: string, name: string, style = ""): SampleInfo => ({ id, source, name, style, frames: 30, fps: 30, duration: 1 });
const list = [s("b2", "bandai", "walk 10", "happy"), s("b1", "bandai", "walk 2", "angry"), s("x1", "beat2", "speech 1", "neutral")];

describe("sample list", () => {
  it("filters on every word, case-insensitively", () => {
    expect(filterSamples(list, "").length).toBe(3);
    expect(filterSamples(list, "WALK").map((x) => x.id)).toEqual(["b2", "b1"]);
    expect(filterSamples(list, "walk angry").map((x) => x.id)).toEqual(["b1"]);
    expect(filterSamples(list, "beat2").map((x) => x.id)).toEqual(["x1"]);
  });

  it("groups by source and sorts names naturally", () => {
    const groups = groupBySource(list);
    expect(groups.map((g) => g.source)).toEqual(["bandai", "beat2"]);
    expect(groups[0]?.samples.map((x) => x.name)).toEqual(["walk 2", "walk 10"]);
  });

  it("formats times", () => {
    expect(formatTime(0)).toBe("0:00.0");
    expect(formatTime(7.25)).toBe("0:07.3");
    expect(formatTime(59.97)).toBe("1:00.0");
    expect(formatTime(125.5)).toBe("2:05.5");
  });
});

describe("api", () => {
  it("keeps well-formed sample entries", () => {
    const body = [{ id: "a", source: "bandai", name: "A", style: "s", frames: 3, fps: 30, duration: 0.1 }, { name: "no id" }, 7];
    expect(parseSampleList(body)).toEqual([{ id: "a", source: "bandai", name: "A", style: "s", frames: 3, fps: 30, duration: 0.1 }]);
    expect(() => parseSampleList({})).toThrow(ApiError);
  });

  it("surfaces the server's detail message", async () => {
    const fake = (async () => new Response(JSON.stringify({ detail: "line 3: expected HIERARCHY" }), { status: 422 })) as typeof fetch;
    await expect(importBvh(new Blob(["nope"]), "bad.bvh", fake)).rejects.toThrow("line 3: expected HIERARCHY");
    const down = (async () => new Response("oops", { status: 502, statusText: "Bad Gateway" })) as typeof fetch;
    await expect(fetchSamples(down)).rejects.toThrow("502 Bad Gateway");
  });

  it("posts the file as multipart field 'file'", async () => {
    let got: FormData | null = null;
    const fake = (async (_url: RequestInfo | URL, init?: RequestInit) => {
      got = init?.body as FormData;
      return new Response(JSON.stringify({ ok: true }), { status: 200 });
    }) as typeof fetch;
    await importBvh(new Blob(["HIERARCHY"]), "x.bvh", fake);
    const file = (got as FormData | null)?.get("file");
    expect(file).toBeInstanceOf(Blob);
    expect((file as File).name).toBe("x.bvh");
  });
});
