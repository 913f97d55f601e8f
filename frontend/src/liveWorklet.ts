/**
 * The AudioWorklet of live mode: the microphone at the context's rate in, 40 ms blocks of
 * 16 kHz s16le out to the page (transferred, not copied), as captured: the page sends each one
 * over the WebSocket. Loaded with `audioWorklet.addModule` from the URL vite gives for
 * `liveWorklet.ts?worker&url` (bundled with `liveAudio.ts`, dev and build alike).
 *
 * Messages in: "flush" (send the partial block, then {type: "flushed"}). Out:
 * {type: "pcm", pcm: ArrayBuffer, end: samples sent so far including this block}.
 */
import { Blocker, Downsampler, LIVE_BLOCK_SAMPLES, LIVE_PROCESSOR, mixToMono, toS16le } from "./liveAudio";

// The worklet scope's globals (not in lib.dom): declared here, in this module only.
declare const sampleRate: number;
declare class AudioWorkletProcessor {
  readonly port: MessagePort;
}
declare function registerProcessor(name: string, ctor: new () => AudioWorkletProcessor & { process(inputs: Float32Array[][]): boolean }): void;

class LiveCapture extends AudioWorkletProcessor {
  private readonly down = new Downsampler(sampleRate);
  private readonly blocks = new Blocker(LIVE_BLOCK_SAMPLES);
  private sent = 0;

  constructor() {
    super();
    this.port.onmessage = (ev: MessageEvent) => {
      if (ev.data !== "flush") return;
      const rest = this.blocks.flush();
      if (rest.length) this.post(rest);
      this.port.postMessage({ type: "flushed" });
    };
  }

  process(inputs: Float32Array[][]): boolean {
    const input = inputs[0];
    // No input connected (yet): nothing to send, keep the node alive.
    if (!input || input.length === 0) return true;
    for (const block of this.blocks.push(this.down.push(mixToMono(input)))) this.post(block);
    return true;
  }

  private post(samples: Float32Array): void {
    const pcm = toS16le(samples);
    this.sent += samples.length;
    this.port.postMessage({ type: "pcm", pcm, end: this.sent }, [pcm]);
  }
}

registerProcessor(LIVE_PROCESSOR, LiveCapture);
