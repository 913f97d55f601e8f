/**
 * "Download video": the stage and the take's audio recorded in the page as .webm, in real
 * time (MediaRecorder on the canvas stream plus the audio element's sound, taken through
 * Web Audio so it still plays aloud). The take plays once from the start while it records;
 * progress is the audio's position.
 */
import { FPS } from "./constants";

/** The first container / codec pair this browser's MediaRecorder can write, or null. */
export function videoMimeType(isSupported: (type: string) => boolean): string | null {
  for (const t of ["video/webm;codecs=vp9,opus", "video/webm;codecs=vp8,opus", "video/webm"]) if (isSupported(t)) return t;
  return null;
}

/** Web Audio graph per audio element (an element can be routed through Web Audio only once). */
const routed = new WeakMap<HTMLMediaElement, { ctx: AudioContext; stream: MediaStream }>();

function audioStream(audio: HTMLMediaElement): { ctx: AudioContext; stream: MediaStream } {
  let r = routed.get(audio);
  if (!r) {
    const ctx = new AudioContext();
    const source = ctx.createMediaElementSource(audio);
    const dest = ctx.createMediaStreamDestination();
    source.connect(ctx.destination); // still heard
    source.connect(dest);
    r = { ctx, stream: dest.stream };
    routed.set(audio, r);
  }
  return r;
}

export interface RecordOptions {
  readonly canvas: HTMLCanvasElement;
  readonly audio: HTMLAudioElement;
  /** Start playback at 0 (the app's transport, so the pose follows the audio). */
  readonly playFromStart: () => void;
  readonly onProgress?: (fraction: number) => void;
  readonly fps?: number;
}

/** Record the take once through; resolves with the .webm when the audio has ended. */
export async function recordTake(opts: RecordOptions): Promise<Blob> {
  const type = typeof MediaRecorder === "undefined" ? null : videoMimeType((t) => MediaRecorder.isTypeSupported(t));
  if (!type) throw new Error("this browser cannot record video (no MediaRecorder for WebM)");
  const { ctx, stream: sound } = audioStream(opts.audio);
  await ctx.resume();
  const stream = new MediaStream([...opts.canvas.captureStream(opts.fps ?? FPS).getVideoTracks(), ...sound.getAudioTracks()]);
  const recorder = new MediaRecorder(stream, { mimeType: type, videoBitsPerSecond: 4_000_000 });
  const chunks: Blob[] = [];
  recorder.ondataavailable = (e) => {
    if (e.data.size) chunks.push(e.data);
  };
  const stopped = new Promise<void>((resolve, reject) => {
    recorder.onstop = () => resolve();
    recorder.onerror = () => reject(new Error("the recording failed"));
  });
  const audio = opts.audio;
  let raf = 0;
  const tick = () => {
    if (Number.isFinite(audio.duration) && audio.duration > 0) opts.onProgress?.(Math.min(1, audio.currentTime / audio.duration));
    raf = requestAnimationFrame(tick);
  };
  const ended = new Promise<void>((resolve) => audio.addEventListener("ended", () => resolve(), { once: true }));
  recorder.start(250);
  opts.playFromStart();
  tick();
  try {
    await ended;
  } finally {
    cancelAnimationFrame(raf);
    if (recorder.state !== "inactive") recorder.stop();
    for (const t of stream.getVideoTracks()) t.stop();
  }
  await stopped;
  opts.onProgress?.(1);
  return new Blob(chunks, { type: "video/webm" });
}
