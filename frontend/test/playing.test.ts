import { describe, expect, it } from "vitest";
import { filePlaying, playingLabel, playingSample, playingTake, playingUnit, samePlaying, samplePlaying, takePlaying, unitPlaying } from "../src/playing";

describe("what plays", () => {
  it("is spelt for the test hook as before", () => {
    expect(playingLabel(takePlaying("abc"))).toBe("take:abc");
    expect(playingLabel(unitPlaying("wave-01"))).toBe("library:wave-01");
    expect(playingLabel(filePlaying("bvh", "x.bvh"))).toBe("bvh:x.bvh");
    expect(playingLabel(filePlaying("json", "x.json"))).toBe("file:x.json");
    expect(playingLabel(samplePlaying("bandai/wave"))).toBe("bandai/wave");
    expect(playingLabel(null)).toBeNull();
  });

  it("is told apart by kind, not by the text of an id", () => {
    // A sample whose id reads like a take's label is still a sample.
    const odd = samplePlaying("take:abc");
    expect(samePlaying(odd, takePlaying("abc"))).toBe(false);
    expect(playingTake(odd)).toBeNull();
    expect(playingSample(odd)).toBe("take:abc");
    expect(samePlaying(takePlaying("abc"), takePlaying("abc"))).toBe(true);
    expect(samePlaying(null, null)).toBe(true);
    expect(samePlaying(unitPlaying("a"), null)).toBe(false);
    expect(playingUnit(unitPlaying("a"))).toBe("a");
    expect(playingUnit(takePlaying("a"))).toBeNull();
  });
});
