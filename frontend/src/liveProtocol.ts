/**
 * The live protocol's page side, pure (docs/LIVE.md; /api/live): the messages the page sends,
 * the server's messages parsed into a union (anything else is null, never a throw), and every
 * close code and microphone failure turned into a sentence fit to show a person.
 */
import { LIVE_SAMPLE_RATE } from "./liveAudio";
import type { LiveState } from "./liveReport";
import { formatTime } from "./sampleList";

export interface StartOptions {
  readonly style: string;
  readonly seed: number;
  readonly save: boolean;
}

export function startMessage(o: StartOptions): string {
  return JSON.stringify({ type: "start", sampleRate: LIVE_SAMPLE_RATE, format: "s16le", style: o.style, seed: o.seed, save: o.save });
}

export const STOP_MESSAGE = JSON.stringify({ type: "stop" });

export interface LiveWord {
  readonly word: string;
  readonly start: number;
  readonly end: number;
}

export type ServerMessage =
  | { readonly type: "ready"; readonly session: string; readonly fps: number; readonly joints: readonly string[]; readonly delaySeconds: number; readonly maxSeconds: number | null }
  | { readonly type: "frames"; readonly start: number; readonly frames: readonly unknown[] }
  | { readonly type: "words"; readonly words: readonly LiveWord[] }
  | { readonly type: "segments"; readonly segments: readonly unknown[] }
  | { readonly type: "take"; readonly id: string }
  | { readonly type: "error"; readonly message: string; readonly retryAfter: number | null };

const finite = (v: unknown): v is number => typeof v === "number" && Number.isFinite(v);
const count = (v: unknown): v is number => finite(v) && Number.isInteger(v) && v >= 0;

function words(v: unknown): LiveWord[] | null {
  if (!Array.isArray(v)) return null;
  const out: LiveWord[] = [];
  for (const w of v as unknown[]) {
    if (typeof w !== "object" || w === null) return null;
    const r = w as Record<string, unknown>;
    if (typeof r.word !== "string" || !finite(r.start) || !finite(r.end)) return null;
    out.push({ word: r.word, start: r.start, end: r.end });
  }
  return out;
}

/** One text message from the server; null when it is not one the protocol defines. */
export function parseServerMessage(text: string): ServerMessage | null {
  let doc: unknown;
  try {
    doc = JSON.parse(text);
  } catch {
    return null;
  }
  if (typeof doc !== "object" || doc === null || Array.isArray(doc)) return null;
  const r = doc as Record<string, unknown>;
  switch (r.type) {
    case "ready": {
      if (typeof r.session !== "string" || !finite(r.fps) || r.fps <= 0 || !finite(r.delaySeconds) || r.delaySeconds < 0) return null;
      if (!Array.isArray(r.joints) || r.joints.length === 0 || !r.joints.every((j) => typeof j === "string")) return null;
      const maxSeconds = finite(r.maxSeconds) && r.maxSeconds > 0 ? r.maxSeconds : null;
      return { type: "ready", session: r.session, fps: r.fps, joints: r.joints as string[], delaySeconds: r.delaySeconds, maxSeconds };
    }
    case "frames":
      return count(r.start) && Array.isArray(r.frames) ? { type: "frames", start: r.start, frames: r.frames } : null;
    case "words": {
      const w = words(r.words);
      return w ? { type: "words", words: w } : null;
    }
    case "segments":
      return Array.isArray(r.segments) ? { type: "segments", segments: r.segments } : null;
    case "take":
      return typeof r.id === "string" && r.id ? { type: "take", id: r.id } : null;
    case "error":
      return {
        type: "error",
        message: typeof r.message === "string" ? r.message : "",
        retryAfter: finite(r.retryAfter) && r.retryAfter >= 0 ? r.retryAfter : null,
      };
    default:
      return null;
  }
}

/** How a session ended, as the page learned it: the close code, and the error message sent before it. */
export interface LiveEnd {
  readonly code: number;
  /** The `error` message's text ("" when none came). */
  readonly message: string;
  readonly retryAfter: number | null;
  /** A `take` message came: the take is saved. */
  readonly saved: boolean;
  /** The session's time limit from `ready`, seconds. */
  readonly maxSeconds: number | null;
  /** Whether `ready` ever came (else: the server never took the session). */
  readonly started: boolean;
}

export interface EndText {
  readonly text: string;
  /** "done": a normal end; "error": shown as an error. */
  readonly kind: "done" | "error";
}

const sentence = (s: string) => (s && !/[.!?]$/.test(s) ? `${s}.` : s);
const withDetail = (base: string, detail: string) => (detail ? `${base}: ${sentence(detail)}` : `${base}.`);

/** What to tell the person when the live connection closed. */
export function endText(e: LiveEnd): EndText {
  const detail = e.message.trim();
  switch (e.code) {
    case 1000:
      return e.saved ? { text: "Saved: the take is in the history.", kind: "done" } : { text: "Live session ended (not saved).", kind: "done" };
    case 4408: {
      const limit = e.maxSeconds !== null ? ` (${Math.round(e.maxSeconds)} s)` : "";
      return { text: `Time limit reached${limit}${e.saved ? ": the take is saved in the history." : "."}`, kind: e.saved ? "done" : "error" };
    }
    case 1013: {
      const retry = e.retryAfter !== null ? ` Try again in ${Math.max(1, Math.ceil(e.retryAfter))} s.` : " Try again in a moment.";
      return { text: `Live mode is busy: too many live sessions right now.${retry}`, kind: "error" };
    }
    case 1003:
      return { text: withDetail("The server refused the audio format", detail), kind: "error" };
    case 1008:
      return { text: withDetail("The server refused the live session", detail || "this page's address or the audio's pace is not allowed"), kind: "error" };
    case 1009:
      return { text: withDetail("An audio message was too big for the server", detail), kind: "error" };
    case 4400:
      return { text: withDetail("The server did not understand a message from the page", detail), kind: "error" };
    case 1011:
      return { text: withDetail("The live session failed on the server", detail), kind: "error" };
    case 1001:
      return { text: "The server went away (restarting?). Try again in a moment.", kind: "error" };
    case 1006:
      return {
        text: e.started
          ? "The connection to the server was lost mid-session."
          : "Could not reach live mode on the server (offline, or a server without live mode).",
        kind: "error",
      };
    default:
      return { text: withDetail(`The live session closed (code ${e.code})`, detail), kind: "error" };
  }
}

/** A getUserMedia / AudioContext failure as a sentence (DOMException names, see MediaDevices.getUserMedia). */
export function micErrorText(e: unknown): string {
  const name = typeof e === "object" && e !== null && "name" in e ? String((e as { name: unknown }).name) : "";
  switch (name) {
    case "NotAllowedError":
    case "SecurityError":
      return "The microphone was refused: allow it for this site (the icon in the address bar) to use live mode.";
    case "NotFoundError":
    case "OverconstrainedError":
      return "No microphone found: connect one to use live mode.";
    case "NotReadableError":
    case "AbortError":
      return "The microphone could not be opened (another application may be using it).";
    default:
      return `The microphone could not be used: ${e instanceof Error ? e.message : String(e)}`;
  }
}

/** The status line under the Live button for a state (the end of a session says `endText`). */
export function liveStatusText(state: LiveState, s: { seconds: number; delay: number | null; max: number | null }): string {
  switch (state) {
    case "connecting":
      return "Connecting… (allow the microphone if the browser asks)";
    case "live": {
      const delay = s.delay !== null ? ` · the character moves ${s.delay.toFixed(1)} s behind you` : "";
      return `Live: speak${delay} · ${formatTime(s.seconds)}${s.max !== null ? ` of ${formatTime(s.max)}` : ""}`;
    }
    case "stopping":
      return "Stopping: saving the take…";
    case "saved":
      return "Saved: the take is in the history.";
    case "ended":
      return "Live session ended.";
    case "failed":
      return "Live mode failed.";
  }
}
