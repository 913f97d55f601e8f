/**
 * One live session: the microphone through the AudioWorklet (liveWorklet.ts) to `/api/live`,
 * the server's frames into a `LivePlayer`, and how it ended (liveProtocol.ts `endText`).
 *
 * Decisions: the microphone is opened before the socket, so a refusal costs the server
 * nothing; audio captured before `ready` is not sent (the session clock starts at the first
 * sample the server gets, which is the first sample after `ready`); on stop the worklet's
 * partial block goes out first, then `stop`, then the page waits for the server's close
 * (the take id comes just before it). Every block's arrival is stamped into the capture
 * clock, and its 10 ms loudness kept with its capture time: the delay measurement
 * (e2e/measure/live-delay.spec.ts) finds syllable onsets in what was really sent.
 */
import workletUrl from "./liveWorklet.ts?worker&url";
import { blockRms, LIVE_PROCESSOR, LIVE_SAMPLE_RATE } from "./liveAudio";
import { LivePlayer } from "./livePlayer";
import { endText, micErrorText, parseServerMessage, startMessage, STOP_MESSAGE, type EndText, type LiveEnd, type LiveWord, type StartOptions } from "./liveProtocol";
import { CaptureClock } from "./liveSchedule";
import type { LiveState } from "./liveReport";
import { AUDIO_CONSTRAINTS } from "./recorder";


/** Loudness is kept per this many session samples (10 ms). */
export const ENVELOPE_BLOCK = LIVE_SAMPLE_RATE / 100;
/** How long the page waits for the server to finish after `stop` (s): a 10-minute session on a busy machine took 83 s. */
const STOP_TIMEOUT_S = 180;
/** How long the page waits for `ready` (the server loads its models at its first session) (s). */
const READY_TIMEOUT_S = 40;
/** Loudness values kept (an hour of 10 ms blocks; then no more are kept). */
const ENVELOPE_MAX = 360_000;

export interface LiveEvents {
  onState?(state: LiveState): void;
  onWords?(words: readonly LiveWord[]): void;
  /** The session is over (any way); `takeId` when the take was saved. */
  onEnd?(text: EndText, takeId: string | null): void;
}

/** The `/api/live` URL on this page's host. */
export function liveUrl(loc: Pick<Location, "protocol" | "host">): string {
  return `${loc.protocol === "https:" ? "wss" : "ws"}://${loc.host}/api/live`;
}

export class LiveSession {
  private _state: LiveState = "connecting";
  readonly clock = new CaptureClock(LIVE_SAMPLE_RATE);
  player: LivePlayer | null = null;
  session: string | null = null;
  maxSeconds: number | null = null;
  takeId: string | null = null;
  /** Session samples sent. */
  samplesSent = 0;
  /** Loudness per 10 ms of what was sent, and the page time each stretch was captured (ms). */
  readonly envelope: number[] = [];
  readonly envelopeAt: number[] = [];
  /** Messages from the server the page could not read. */
  badMessages = 0;
  /** Words recognised so far. */
  readonly words: LiveWord[] = [];
  end: EndText | null = null;
  /** performance.now() at start, at `ready`, at stop. */
  readonly startedAt = performance.now();
  readyAt: number | null = null;
  private ws: WebSocket | null = null;
  private stream: MediaStream | null = null;
  private context: AudioContext | null = null;
  private node: AudioWorkletNode | null = null;
  private error: { message: string; retryAfter: number | null } | null = null;
  private timer: number | undefined;
  private level_ = 0;
  private lastInputLatency: number | null = null;

  constructor(
    private readonly opts: StartOptions,
    private readonly events: LiveEvents = {},
    private readonly url = liveUrl(location),
  ) {}

  static get supported(): boolean {
    return typeof AudioWorkletNode !== "undefined" && typeof WebSocket !== "undefined" && !!navigator.mediaDevices?.getUserMedia;
  }

  get state(): LiveState {
    return this._state;
  }

  /** Loudness of the last block sent, [0, 1]. */
  get level(): number {
    return this.level_;
  }

  /**
   * The microphone track's input latency (capture to delivery, ms; Chromium's
   * MediaStreamTrack.stats), the part of the delay before the page sees a sample; null where unknown.
   */
  get inputLatencyMs(): number | null {
    const track = this.stream?.getAudioTracks()[0] as (MediaStreamTrack & { stats?: { averageLatency?: unknown } }) | undefined;
    const v = track?.stats?.averageLatency;
    if (typeof v === "number" && Number.isFinite(v)) this.lastInputLatency = v;
    return this.lastInputLatency;
  }

  /** Seconds of audio sent. */
  get seconds(): number {
    return this.samplesSent / LIVE_SAMPLE_RATE;
  }

  get over(): boolean {
    return this._state === "saved" || this._state === "ended" || this._state === "failed";
  }

  /** Microphone, worklet, then the socket; resolves once connecting is under way (or it failed). */
  async start(): Promise<void> {
    this.set("connecting");
    try {
      this.stream = await navigator.mediaDevices.getUserMedia({ audio: AUDIO_CONSTRAINTS });
    } catch (e) {
      return this.finish({ text: micErrorText(e), kind: "error" });
    }
    if (this.over) return this.release(); // stopped while the browser asked
    try {
      const ctx = new AudioContext();
      this.context = ctx;
      if (ctx.state !== "running") await Promise.race([ctx.resume(), new Promise((r) => window.setTimeout(r, 1500))]);
      if (ctx.state !== "running") return this.finish({ text: "The browser did not let the page listen yet: press Live again.", kind: "error" });
      await ctx.audioWorklet.addModule(workletUrl);
      if (this.over) return this.release();
      const node = new AudioWorkletNode(ctx, LIVE_PROCESSOR, { numberOfInputs: 1, numberOfOutputs: 0, channelCount: 1, channelCountMode: "explicit" });
      node.port.onmessage = (ev: MessageEvent) => this.onWorklet(ev.data);
      ctx.createMediaStreamSource(this.stream).connect(node);
      this.node = node;
    } catch (e) {
      return this.finish({ text: micErrorText(e), kind: "error" });
    }
    this.connect();
  }

  /** The person stopped: send what is left, then `stop`; the server closes when the take is saved. */
  stop(): void {
    if (this._state === "connecting") {
      // Nothing was made: close without a take.
      this.ws?.close(1000);
      this.release();
      return this.finish({ text: "Live session cancelled.", kind: "done" });
    }
    if (this._state !== "live") return;
    this.set("stopping");
    if (this.node) this.node.port.postMessage("flush");
    else this.sendStop();
    this.timer = window.setTimeout(() => {
      this.ws?.close(1000);
      this.finish({ text: `The server did not finish the take within ${STOP_TIMEOUT_S} s.`, kind: "error" });
    }, STOP_TIMEOUT_S * 1000);
  }

  /** Drop the session at once (kiosk reset, page leaving): the server keeps what it saves on a drop. */
  abort(): void {
    this.ws?.close(1000);
    this.release();
    if (!this.over) this.finish({ text: "Live session closed.", kind: "done" });
  }

  private set(state: LiveState): void {
    this._state = state;
    this.events.onState?.(state);
  }

  private connect(): void {
    const ws = new WebSocket(this.url);
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    ws.onopen = () => ws.send(startMessage(this.opts));
    // A socket that never opens (a proxy that does not pass WebSockets) must not leave the person waiting.
    this.timer = window.setTimeout(() => {
      if (this.readyAt !== null) return;
      ws.close(1000);
      this.finish({ text: `The server did not start the live session within ${READY_TIMEOUT_S} s.`, kind: "error" });
    }, READY_TIMEOUT_S * 1000);
    ws.onmessage = (ev: MessageEvent) => {
      if (typeof ev.data === "string") this.onMessage(ev.data);
    };
    ws.onclose = (ev: CloseEvent) => this.onClose(ev.code);
  }

  private onMessage(text: string): void {
    const msg = parseServerMessage(text);
    if (!msg) {
      this.badMessages++;
      console.warn(`live: a message the page does not know: ${text.slice(0, 120)}`);
      return;
    }
    switch (msg.type) {
      case "ready":
        window.clearTimeout(this.timer);
        this.session = msg.session;
        this.maxSeconds = msg.maxSeconds;
        this.readyAt = performance.now();
        this.player = new LivePlayer({ fps: msg.fps, joints: msg.joints, delaySeconds: msg.delaySeconds }, this.clock);
        if (this._state === "connecting") this.set("live");
        return;
      case "frames":
        try {
          this.player?.add(msg.start, msg.frames);
        } catch (e) {
          this.badMessages++;
          console.warn(`live: frames the page cannot read: ${e instanceof Error ? e.message : String(e)}`);
        }
        return;
      case "words":
        this.words.push(...msg.words);
        this.events.onWords?.(this.words);
        return;
      case "segments":
        return; // placed units show in the saved take's timeline
      case "take":
        this.takeId = msg.id;
        return;
      case "error":
        this.error = { message: msg.message, retryAfter: msg.retryAfter };
        return;
    }
  }

  private onWorklet(data: unknown): void {
    if (typeof data !== "object" || data === null) return;
    const d = data as { type?: unknown; pcm?: unknown };
    if (d.type === "flushed") return this.sendStop();
    if (d.type !== "pcm" || !(d.pcm instanceof ArrayBuffer)) return;
    const ws = this.ws;
    // Before `ready` nothing is sent; after `stop` only the flushed rest.
    if (!ws || ws.readyState !== WebSocket.OPEN || this.readyAt === null || (this._state !== "live" && this._state !== "stopping")) return;
    const at = performance.now();
    const start = this.samplesSent;
    ws.send(d.pcm);
    this.samplesSent += d.pcm.byteLength / 2;
    this.clock.add(this.samplesSent, at);
    const rms = blockRms(d.pcm, ENVELOPE_BLOCK);
    rms.forEach((v, j) => {
      if (this.envelope.length >= ENVELOPE_MAX) return;
      this.envelope.push(v);
      this.envelopeAt.push(this.clock.captureTime(start + j * ENVELOPE_BLOCK));
    });
    this.level_ = Math.max(0, ...rms);
  }

  private sendStop(): void {
    if (this.ws?.readyState === WebSocket.OPEN) this.ws.send(STOP_MESSAGE);
    this.release(); // the microphone is free as soon as the last audio is out
  }

  private onClose(code: number): void {
    window.clearTimeout(this.timer);
    this.release();
    if (this.over) return;
    const end: LiveEnd = {
      code, message: this.error?.message ?? "", retryAfter: this.error?.retryAfter ?? null,
      saved: this.takeId !== null, maxSeconds: this.maxSeconds, started: this.readyAt !== null,
    };
    this.finish(endText(end));
  }

  private finish(text: EndText): void {
    window.clearTimeout(this.timer);
    this.release();
    if (this.over) return;
    this.end = text;
    this.set(this.takeId !== null ? "saved" : text.kind === "error" ? "failed" : "ended");
    this.events.onEnd?.(text, this.takeId);
  }

  private release(): void {
    for (const t of this.stream?.getTracks() ?? []) t.stop();
    this.stream = null;
    if (this.node) this.node.port.onmessage = null;
    this.node?.disconnect();
    this.node = null;
    void this.context?.close().catch(() => undefined);
    this.context = null;
  }
}
