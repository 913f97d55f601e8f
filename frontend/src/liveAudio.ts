/**
 * Live mode's audio maths, pure (the AudioWorklet `liveWorklet.ts` runs it on the audio thread;
 * the tests run it here): mono at the context's rate in, 16 kHz s16le out, as the live protocol
 * asks (docs/LIVE.md).
 *
 * Decision: a streaming windowed-sinc low-pass evaluated at each output sample's fractional
 * input position, not a library resampler or an OfflineAudioContext: it works at any ratio
 * (48 kHz and 44.1 kHz contexts both occur), keeps state across the 128-sample render quanta
 * so chunking never changes the output, and its latency is half the window (~0.5 ms at 48 kHz).
 * Cut-off 0.45 of the output rate (7.2 kHz): speech recognition needs nothing above it and
 * what is above 8 kHz must not fold back into the band.
 */

/** The rate the live protocol carries. */
export const LIVE_SAMPLE_RATE = 16000;
/** Samples per binary message: 40 ms (the protocol wants 20-100 ms, at most 1 s). */
export const LIVE_BLOCK_SAMPLES = 640;
/** The AudioWorkletProcessor's registered name (liveWorklet.ts). */
export const LIVE_PROCESSOR = "gesticulate-live-capture";
/** Output samples' worth of sinc lobes on each side of a tap centre. */
const HALF_LOBES = 8;
const CUTOFF = 0.45;

/** Blackman window on [-1, 1]. */
function blackman(x: number): number {
  const t = (x + 1) / 2;
  return 0.42 - 0.5 * Math.cos(2 * Math.PI * t) + 0.08 * Math.cos(4 * Math.PI * t);
}

/** Streaming resampler (any ratio) with an anti-alias low-pass; push input, get what is ready. */
export class Downsampler {
  private readonly ratio: number;
  /** Normalised cut-off (cycles per input sample). */
  private readonly cut: number;
  /** Half the window, input samples. */
  private readonly half: number;
  private hist = new Float32Array(0);
  /** Absolute input index of hist[0]. */
  private base = 0;
  /** Index of the next output sample. */
  private next = 0;

  constructor(readonly inRate: number, readonly outRate = LIVE_SAMPLE_RATE) {
    if (!(inRate > 0) || !(outRate > 0)) throw new Error(`bad sample rates ${inRate} -> ${outRate}`);
    this.ratio = inRate / outRate;
    this.cut = CUTOFF * Math.min(1, 1 / this.ratio);
    this.half = Math.ceil(HALF_LOBES * Math.max(1, this.ratio));
  }

  /** Push input samples; returns the output samples they complete (possibly none). */
  push(input: Float32Array): Float32Array {
    const joined = new Float32Array(this.hist.length + input.length);
    joined.set(this.hist);
    joined.set(input, this.hist.length);
    const end = this.base + joined.length; // absolute index after the last input sample
    const out: number[] = [];
    for (;;) {
      const pos = this.next * this.ratio;
      const hi = Math.floor(pos) + this.half;
      if (hi >= end) break;
      const lo = Math.max(Math.ceil(pos) - this.half, 0);
      let acc = 0;
      let wsum = 0;
      for (let i = lo; i <= hi; i++) {
        const x = i - pos;
        const arg = 2 * this.cut * x;
        const sinc = arg === 0 ? 1 : Math.sin(Math.PI * arg) / (Math.PI * arg);
        const w = sinc * blackman(x / (this.half + 1));
        acc += w * (joined[i - this.base] as number);
        wsum += w;
      }
      out.push(wsum !== 0 ? acc / wsum : 0); // unit gain at DC whatever the fraction
      this.next++;
    }
    // Keep what the next output's window reaches back to.
    const keepFrom = Math.max(this.base, Math.ceil(this.next * this.ratio) - this.half);
    this.hist = joined.slice(keepFrom - this.base);
    this.base = keepFrom;
    return Float32Array.from(out);
  }
}

/** Float samples in [-1, 1] (clamped) as signed 16-bit little-endian PCM. */
export function toS16le(samples: Float32Array): ArrayBuffer {
  const buf = new ArrayBuffer(samples.length * 2);
  const view = new DataView(buf);
  for (let i = 0; i < samples.length; i++) {
    const s = Math.max(-1, Math.min(1, samples[i] as number));
    view.setInt16(i * 2, Math.round(s < 0 ? s * 32768 : s * 32767), true);
  }
  return buf;
}

/** The mean of the channels of one render quantum (a mono microphone is one channel already). */
export function mixToMono(channels: readonly Float32Array[]): Float32Array {
  const first = channels[0];
  if (!first) return new Float32Array(0);
  if (channels.length === 1) return first;
  const out = new Float32Array(first.length);
  for (const ch of channels) for (let i = 0; i < out.length; i++) out[i] = (out[i] as number) + (ch[i] as number) / channels.length;
  return out;
}

/** Collects samples into blocks of a fixed size (the binary messages). */
export class Blocker {
  private buf: Float32Array;
  private fill = 0;

  constructor(readonly size = LIVE_BLOCK_SAMPLES) {
    this.buf = new Float32Array(size);
  }

  /** Add samples; returns the blocks they complete. */
  push(samples: Float32Array): Float32Array[] {
    const done: Float32Array[] = [];
    let i = 0;
    while (i < samples.length) {
      const n = Math.min(this.size - this.fill, samples.length - i);
      this.buf.set(samples.subarray(i, i + n), this.fill);
      this.fill += n;
      i += n;
      if (this.fill === this.size) {
        done.push(this.buf);
        this.buf = new Float32Array(this.size);
        this.fill = 0;
      }
    }
    return done;
  }

  /** What is left (a partial block), emptied. */
  flush(): Float32Array {
    const rest = this.buf.slice(0, this.fill);
    this.fill = 0;
    return rest;
  }
}

/** RMS of each `block`-sample stretch of s16le PCM, in [0, 1] (a last partial stretch is left out). */
export function blockRms(pcm: ArrayBuffer, block: number): number[] {
  const view = new DataView(pcm);
  const n = Math.floor(pcm.byteLength / 2);
  const out: number[] = [];
  for (let b = 0; b + block <= n; b += block) {
    let acc = 0;
    for (let i = b; i < b + block; i++) {
      const s = view.getInt16(i * 2, true) / 32768;
      acc += s * s;
    }
    out.push(Math.sqrt(acc / block));
  }
  return out;
}
