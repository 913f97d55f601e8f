/**
 * Microphone recording with MediaRecorder. Echo cancellation, noise suppression and automatic
 * gain are switched off: they pump the level and smear onsets, and the gesture timing follows
 * the speech's energy and onsets.
 */

export const AUDIO_CONSTRAINTS: MediaTrackConstraints = {
  echoCancellation: false,
  noiseSuppression: false,
  autoGainControl: false,
  channelCount: 1,
};

/** Containers in order of preference (the backend decodes them all). */
const MIME_TYPES = ["audio/webm;codecs=opus", "audio/webm", "audio/ogg;codecs=opus", "audio/mp4", "audio/mp4;codecs=mp4a.40.2"];

/** The first type this browser's MediaRecorder can write, or "" for its default. */
export function pickMimeType(isSupported: (type: string) => boolean): string {
  return MIME_TYPES.find((t) => isSupported(t)) ?? "";
}

/** A file name for a recording of `mime` type (the server sniffs content, the name is for people). */
export function recordingName(mime: string, when: Date): string {
  const ext = mime.startsWith("audio/ogg") ? "ogg" : mime.startsWith("audio/mp4") ? "m4a" : "webm";
  const stamp = when.toISOString().slice(0, 19).replace(/[-:]/g, "").replace("T", "-");
  return `recording-${stamp}.${ext}`;
}

/** RMS of 8-bit time-domain samples (128 = silence), in [0, 1]. */
export function rmsLevel(samples: Uint8Array): number {
  if (samples.length === 0) return 0;
  let sum = 0;
  for (const v of samples) {
    const x = (v - 128) / 128;
    sum += x * x;
  }
  return Math.sqrt(sum / samples.length);
}

export interface Recording {
  readonly blob: Blob;
  readonly filename: string;
  readonly seconds: number;
}

export class Recorder {
  private stream: MediaStream | null = null;
  private recorder: MediaRecorder | null = null;
  private chunks: Blob[] = [];
  private context: AudioContext | null = null;
  private analyser: AnalyserNode | null = null;
  private levelBuf = new Uint8Array(0);
  private started = 0;
  private stopTimer: number | undefined;
  private finished: ((r: Recording) => void) | null = null;
  private failed: ((e: unknown) => void) | null = null;

  /** `maxSeconds` stops the recording by itself (the server has a duration limit too). */
  constructor(private readonly maxSeconds = 60) {}

  static get supported(): boolean {
    return typeof MediaRecorder !== "undefined" && !!navigator.mediaDevices?.getUserMedia;
  }

  get recording(): boolean {
    return this.recorder?.state === "recording";
  }

  get elapsed(): number {
    return this.recording ? (performance.now() - this.started) / 1000 : 0;
  }

  /** Microphone level now, [0, 1] (0 when not recording). */
  level(): number {
    if (!this.analyser) return 0;
    this.analyser.getByteTimeDomainData(this.levelBuf);
    return rmsLevel(this.levelBuf);
  }

  /** Ask for the microphone and start; `done` resolves with the recording once `stop()` is called (or at the limit). */
  async start(): Promise<{ done: Promise<Recording> }> {
    if (this.recording) throw new Error("already recording");
    const stream = await navigator.mediaDevices.getUserMedia({ audio: AUDIO_CONSTRAINTS });
    const mimeType = pickMimeType((t) => MediaRecorder.isTypeSupported(t));
    const recorder = new MediaRecorder(stream, mimeType ? { mimeType } : {});
    this.stream = stream;
    this.recorder = recorder;
    this.chunks = [];
    try {
      this.context = new AudioContext();
      this.analyser = this.context.createAnalyser();
      this.analyser.fftSize = 1024;
      this.levelBuf = new Uint8Array(this.analyser.fftSize);
      this.context.createMediaStreamSource(stream).connect(this.analyser);
    } catch {
      this.analyser = null; // the level meter is a nicety; recording works without it
    }
    const done = new Promise<Recording>((resolve, reject) => {
      this.finished = resolve;
      this.failed = reject;
    });
    recorder.ondataavailable = (ev) => {
      if (ev.data.size > 0) this.chunks.push(ev.data);
    };
    recorder.onstop = () => {
      const type = recorder.mimeType || mimeType || "audio/webm";
      const seconds = (performance.now() - this.started) / 1000;
      const blob = new Blob(this.chunks, { type });
      this.release();
      if (blob.size === 0) this.failed?.(new Error("the recording is empty"));
      else this.finished?.({ blob, filename: recordingName(type, new Date()), seconds });
    };
    recorder.onerror = (ev) => {
      this.release();
      this.failed?.(new Error(`recording failed: ${String((ev as Event & { error?: unknown }).error ?? "unknown error")}`));
    };
    this.started = performance.now();
    recorder.start(250);
    this.stopTimer = window.setTimeout(() => this.stop(), this.maxSeconds * 1000);
    return { done };
  }

  stop(): void {
    window.clearTimeout(this.stopTimer);
    if (this.recorder && this.recorder.state !== "inactive") this.recorder.stop();
  }

  /** Stop and throw the recording away. */
  cancel(): void {
    this.finished = null;
    this.failed = null;
    this.stop();
    this.release();
  }

  private release(): void {
    window.clearTimeout(this.stopTimer);
    for (const t of this.stream?.getTracks() ?? []) t.stop();
    void this.context?.close().catch(() => undefined);
    this.stream = null;
    this.context = null;
    this.analyser = null;
  }
}
