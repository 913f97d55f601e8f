import { describe, expect, it } from "vitest";
import { Blocker, blockRms, Downsampler, LIVE_SAMPLE_RATE, mixToMono, toS16le } from "../src/liveAudio";

const tone = (hz: number, rate: number, seconds: number, amp = 0.5) =>
  Float32Array.from({ length: Math.round(rate * seconds) }, (_, i) => amp * Math.sin((2 * Math.PI * hz * i) / rate));

/** Amplitude of `hz` in `x` (sampled at `rate`) by correlation, skipping the filter's start. */
function amplitudeAt(x: Float32Array, hz: number, rate: number): number {
  let s = 0;
  let c = 0;
  const from = 200;
  for (let i = from; i < x.length; i++) {
    s += (x[i] as number) * Math.sin((2 * Math.PI * hz * i) / rate);
    c += (x[i] as number) * Math.cos((2 * Math.PI * hz * i) / rate);
  }
  return (2 * Math.hypot(s, c)) / (x.length - from);
}

/** Push `x` through a fresh resampler in chunks of `chunk` samples. */
function resample(x: Float32Array, inRate: number, chunk: number): Float32Array {
  const d = new Downsampler(inRate);
  const parts: number[] = [];
  for (let i = 0; i < x.length; i += chunk) parts.push(...d.push(x.subarray(i, i + chunk)));
  return Float32Array.from(parts);
}

describe("Downsampler", () => {
  for (const inRate of [48000, 44100]) {
    it(`keeps speech-band tones and removes what would fold back (${inRate} Hz -> 16 kHz)`, () => {
      const out = resample(tone(1000, inRate, 1), inRate, 128);
      // One second in is one second out (less the half window still waiting for input).
      expect(out.length).toBeGreaterThan(LIVE_SAMPLE_RATE - 20);
      expect(out.length).toBeLessThanOrEqual(LIVE_SAMPLE_RATE);
      expect(amplitudeAt(out, 1000, LIVE_SAMPLE_RATE)).toBeCloseTo(0.5, 2);
      expect(amplitudeAt(resample(tone(6000, inRate, 1), inRate, 128), 6000, LIVE_SAMPLE_RATE)).toBeGreaterThan(0.45);
      // 12 kHz would alias to 4 kHz at 16 kHz: attenuated by more than 40 dB.
      const aliased = resample(tone(12000, inRate, 1), inRate, 128);
      expect(amplitudeAt(aliased, 4000, LIVE_SAMPLE_RATE)).toBeLessThan(0.005);
    });
  }

  it("gives the same samples whatever the chunk size", () => {
    const x = tone(440, 48000, 0.3).map((v, i) => v + 0.1 * Math.sin(i * 0.37));
    const a = resample(x, 48000, 128);
    const b = resample(x, 48000, 1000);
    const c = resample(x, 48000, 7);
    const n = Math.min(a.length, b.length, c.length);
    expect(n).toBeGreaterThan(4700);
    for (let i = 0; i < n; i++) {
      expect(b[i]).toBeCloseTo(a[i] as number, 6);
      expect(c[i]).toBeCloseTo(a[i] as number, 6);
    }
  });

  it("passes a constant through at unit gain and keeps a 16 kHz input", () => {
    const dc = resample(new Float32Array(4800).fill(0.25), 48000, 128);
    for (const v of dc.subarray(10)) expect(v).toBeCloseTo(0.25, 5);
    const same = resample(tone(1000, 16000, 0.5), 16000, 128);
    expect(amplitudeAt(same, 1000, 16000)).toBeCloseTo(0.5, 2);
  });

  it("refuses a bad rate", () => {
    expect(() => new Downsampler(0)).toThrow();
  });
});

describe("toS16le", () => {
  it("writes clamped, rounded little-endian 16-bit samples", () => {
    const buf = toS16le(Float32Array.from([0, 1, -1, 0.5, -0.5, 2, -3, 1e-5]));
    expect(buf.byteLength).toBe(16);
    const bytes = new Uint8Array(buf);
    expect([bytes[2], bytes[3]]).toEqual([0xff, 0x7f]); // 32767, low byte first
    expect([bytes[4], bytes[5]]).toEqual([0x00, 0x80]); // -32768
    const v = new DataView(buf);
    expect([0, 1, 2, 3, 4, 5, 6, 7].map((i) => v.getInt16(i * 2, true))).toEqual([0, 32767, -32768, 16384, -16384, 32767, -32768, 0]);
  });
});

describe("mixToMono, Blocker, blockRms", () => {
  it("averages channels", () => {
    expect([...mixToMono([Float32Array.from([1, 0]), Float32Array.from([0, 1])])]).toEqual([0.5, 0.5]);
    expect(mixToMono([]).length).toBe(0);
  });

  it("cuts a stream into fixed blocks and flushes the rest", () => {
    const b = new Blocker(4);
    expect(b.push(Float32Array.from([1, 2, 3]))).toEqual([]);
    const done = b.push(Float32Array.from([4, 5, 6, 7, 8, 9]));
    expect(done.map((x) => [...x])).toEqual([[1, 2, 3, 4], [5, 6, 7, 8]]);
    expect([...b.flush()]).toEqual([9]);
    expect(b.flush().length).toBe(0);
  });

  it("measures the loudness of each stretch", () => {
    const pcm = toS16le(Float32Array.from([...new Array(160).fill(0), ...new Array(160).fill(0.5), 0.9]));
    const rms = blockRms(pcm, 160);
    expect(rms).toHaveLength(2);
    expect(rms[0]).toBe(0);
    expect(rms[1]).toBeCloseTo(0.5, 3);
  });
});
