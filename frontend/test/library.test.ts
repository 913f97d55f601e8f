import { describe, expect, it } from "vitest";
import { fetchLibrary, fetchLibraryMotion } from "../src/api";
import { filterUnits, groupByType, parseLibraryList, prettyType, type LibraryUnit } from "../src/library";

const unit = (id: string, type: string, more: Partial<LibraryUnit> = {}): LibraryUnit => ({
  id,
  type,
  description: "",
  sentences: [],
  keywords: [],
  source: "authored",
  licence: "MIT",
  duration: 2,
  frames: 60,
  mirrored: false,
  ...more,
});

const units = [
  unit("21_FINGERS_THREE", "FINGERS_THREE", { description: "Holds up three fingers.", keywords: ["three", "third"], mirrored: true }),
  unit("20_FINGERS_THREE", "FINGERS_THREE", { description: "Holds up three fingers.", keywords: ["three", "third"] }),
  unit("101_WAVE_RIGHT_HAND", "WAVE_RIGHT_HAND", { source: "bandai", sentences: ["Hello over there!"] }),
  unit("9_WAVE_RIGHT_HAND", "WAVE_RIGHT_HAND", { source: "bandai" }),
  unit("5_OK_SIGN", "OK_SIGN", { source: "labanotation", sentences: ["That works for me."], keywords: ["fine"] }),
];
const ids = (list: readonly LibraryUnit[]) => list.map((u) => u.id);

describe("gesture library", () => {
  it("prettifies type names", () => {
    expect(prettyType("FINGERS_THREE")).toBe("Fingers three");
    expect(prettyType("OK_SIGN")).toBe("Ok sign");
    expect(prettyType("BOW")).toBe("Bow");
    expect(prettyType("__")).toBe("Other");
  });

  it("filters on type, description, keywords and sentences, every word, any case", () => {
    expect(filterUnits(units, "").length).toBe(units.length);
    expect(ids(filterUnits(units, "THREE"))).toEqual(["21_FINGERS_THREE", "20_FINGERS_THREE"]);
    expect(ids(filterUnits(units, "fingers three"))).toEqual(["21_FINGERS_THREE", "20_FINGERS_THREE"]);
    expect(ids(filterUnits(units, "wave_right"))).toEqual(["101_WAVE_RIGHT_HAND", "9_WAVE_RIGHT_HAND"]);
    expect(ids(filterUnits(units, "ok sign"))).toEqual(["5_OK_SIGN"]); // the pretty type
    expect(ids(filterUnits(units, "works"))).toEqual(["5_OK_SIGN"]); // a sentence
    expect(ids(filterUnits(units, "fine"))).toEqual(["5_OK_SIGN"]); // a keyword
    expect(ids(filterUnits(units, "hello bandai"))).toEqual(["101_WAVE_RIGHT_HAND"]); // sentence + source
    expect(ids(filterUnits(units, "holds up"))).toEqual(["21_FINGERS_THREE", "20_FINGERS_THREE"]);
    expect(filterUnits(units, "three hello")).toEqual([]);
  });

  it("groups by type, titles sorted, ids in natural order", () => {
    const groups = groupByType(units);
    expect(groups.map((g) => g.title)).toEqual(["Fingers three", "Ok sign", "Wave right hand"]);
    expect(groups.map((g) => g.units.length)).toEqual([2, 1, 2]);
    expect(ids(groups[0]?.units ?? [])).toEqual(["20_FINGERS_THREE", "21_FINGERS_THREE"]);
    expect(ids(groups[2]?.units ?? [])).toEqual(["9_WAVE_RIGHT_HAND", "101_WAVE_RIGHT_HAND"]);
    expect(groupByType([])).toEqual([]);
  });

  it("parses /api/library, keeping the well-formed entries", () => {
    const body = [
      { id: "20_FINGERS_THREE", type: "FINGERS_THREE", description: "d", sentences: ["a", 3, ""], keywords: ["three"], source: "authored", licence: "MIT", duration: 2.5, frames: 75, mirrored: false },
      { id: "x", mirrored: "yes" },
      { type: "NO_ID" },
      null,
    ];
    const list = parseLibraryList(body);
    expect(list).toEqual([
      { id: "20_FINGERS_THREE", type: "FINGERS_THREE", description: "d", sentences: ["a"], keywords: ["three"], source: "authored", licence: "MIT", duration: 2.5, frames: 75, mirrored: false },
      { id: "x", type: "OTHER", description: "", sentences: [], keywords: [], source: "other", licence: "", duration: 0, frames: 0, mirrored: false },
    ]);
    expect(() => parseLibraryList({ units: [] })).toThrow(/did not return a list/);
  });

  it("fetches the list and a unit's motion from /api/library", async () => {
    const urls: string[] = [];
    const fake = (async (url: RequestInfo | URL) => {
      urls.push(String(url));
      return new Response(JSON.stringify(String(url).endsWith("/library") ? [{ id: "a b", type: "T" }] : { format: "gesticulate-motion" }), { status: 200 });
    }) as typeof fetch;
    expect(ids(await fetchLibrary(fake))).toEqual(["a b"]);
    expect(await fetchLibraryMotion("a b", fake)).toEqual({ format: "gesticulate-motion" });
    expect(urls).toEqual(["/api/library", "/api/library/a%20b"]);
    const missing = (async () => new Response(JSON.stringify({ detail: "no gesture unit 'nope'" }), { status: 404 })) as typeof fetch;
    await expect(fetchLibraryMotion("nope", missing)).rejects.toThrow("no gesture unit 'nope'");
  });
});
