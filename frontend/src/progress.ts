/**
 * Job progress: a streaming parser of the take's `text/event-stream`, and the model behind the
 * progress bar (the pipeline's stages, which one runs, how far the whole job is).
 *
 * Why fetch + our own parser rather than EventSource: EventSource reconnects by itself when
 * the server ends the stream after the final event, and hides HTTP errors (a 404 take) behind
 * a bare "error" event; reading the stream ourselves gives one request and real messages.
 */
import { ApiError, errorMessage } from "./api";
import { fetchTake, parseTake, takeUrl, type Take } from "./takesApi";

export const STAGES = ["decode", "transcribe", "retrieve", "generate", "blend", "save"] as const;
export type StageName = (typeof STAGES)[number];

export const STAGE_LABELS: Readonly<Record<StageName, string>> = {
  decode: "Decode",
  transcribe: "Transcribe",
  retrieve: "Retrieve",
  generate: "Generate",
  blend: "Blend",
  save: "Save",
};

export interface SseEvent {
  readonly event: string;
  readonly data: string;
  readonly id: string | null;
}

/**
 * Incremental SSE parser (WHATWG "interpreting an event stream"): feed it chunks as they
 * arrive, in any split; it returns the events completed by each chunk.
 */
export class SseParser {
  private buffer = "";
  private event = "";
  private data: string[] = [];
  private lastId: string | null = null;
  private started = false;

  push(chunk: string): SseEvent[] {
    this.buffer += chunk;
    if (!this.started && this.buffer.length > 0) {
      this.started = true;
      if (this.buffer.charCodeAt(0) === 0xfeff) this.buffer = this.buffer.slice(1);
    }
    const out: SseEvent[] = [];
    for (;;) {
      const m = /\r\n|\r|\n/.exec(this.buffer);
      // A lone trailing \r may be the first half of \r\n: wait for the next chunk.
      if (!m || (m[0] === "\r" && m.index === this.buffer.length - 1)) break;
      const line = this.buffer.slice(0, m.index);
      this.buffer = this.buffer.slice(m.index + m[0].length);
      const ev = this.line(line);
      if (ev) out.push(ev);
    }
    return out;
  }

  private line(line: string): SseEvent | null {
    if (line === "") {
      if (this.data.length === 0) {
        this.event = "";
        return null;
      }
      const ev = { event: this.event || "message", data: this.data.join("\n"), id: this.lastId };
      this.event = "";
      this.data = [];
      return ev;
    }
    if (line.startsWith(":")) return null;
    const colon = line.indexOf(":");
    const field = colon < 0 ? line : line.slice(0, colon);
    let value = colon < 0 ? "" : line.slice(colon + 1);
    if (value.startsWith(" ")) value = value.slice(1);
    if (field === "event") this.event = value;
    else if (field === "data") this.data.push(value);
    else if (field === "id" && !value.includes("\0")) this.lastId = value;
    return null;
  }
}

export interface ProgressUpdate {
  readonly status: string;
  readonly stage: StageName | null;
  /** Of the whole job, [0, 1]. */
  readonly fraction: number;
  /** Of the running stage, [0, 1], when the server says. */
  readonly stageFraction: number | null;
}

function clamp01(v: unknown): number | null {
  return typeof v === "number" && Number.isFinite(v) ? Math.min(1, Math.max(0, v)) : null;
}

export function asStage(v: unknown): StageName | null {
  return STAGES.find((s) => s === v) ?? null;
}

/** The data of a `progress` event; null when it is not the JSON the API sends. */
export function parseProgress(data: string): ProgressUpdate | null {
  let doc: unknown;
  try {
    doc = JSON.parse(data);
  } catch {
    return null;
  }
  if (typeof doc !== "object" || doc === null) return null;
  const r = doc as Record<string, unknown>;
  const fraction = clamp01(r.fraction);
  if (fraction === null) return null;
  return { status: typeof r.status === "string" ? r.status : "running", stage: asStage(r.stage), fraction, stageFraction: clamp01(r.stage_fraction) };
}

export type StageState = "done" | "active" | "pending";

/** Each stage's state for the bar: stages before the running one are done. */
export function stageStates(stage: StageName | null, finished: boolean): Record<StageName, StageState> {
  const at = stage ? STAGES.indexOf(stage) : -1;
  const out = {} as Record<StageName, StageState>;
  STAGES.forEach((s, i) => (out[s] = finished || i < at ? "done" : i === at ? "active" : "pending"));
  return out;
}

export interface ProgressHandlers {
  onProgress(update: ProgressUpdate): void;
  /** With it, the stream also carries `piece` events (`?pieces=true`, streamPlayer.ts): their data as sent. */
  onPiece?(data: string): Promise<void>;
}

const finished = (t: Take) => t.status === "done" || t.status === "failed";

/** Read one event stream; the final take, or null when the stream ended before its final event. */
export async function readStream(id: string, handlers: ProgressHandlers, signal: AbortSignal | undefined, fetchFn: typeof fetch): Promise<Take | null> {
  const url = `${takeUrl(id, "/events")}${handlers.onPiece ? "?pieces=true" : ""}`;
  const res = await fetchFn(url, { headers: { Accept: "text/event-stream" }, ...(signal ? { signal } : {}) });
  if (!res.ok) throw new ApiError(res.status, await errorMessage(res));
  if (!res.body) return null;
  const parser = new SseParser();
  const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
  try {
    for (;;) {
      const { value, done } = await reader.read();
      if (done) return null;
      for (const ev of parser.push(value)) {
        if (ev.event === "piece" && handlers.onPiece) {
          await handlers.onPiece(ev.data);
        } else if (ev.event === "progress") {
          const p = parseProgress(ev.data);
          if (p) handlers.onProgress(p);
        } else if (ev.event === "done" || ev.event === "failed") {
          const take = parseTake(JSON.parse(ev.data));
          if (take) return take;
        }
      }
    }
  } finally {
    reader.releaseLock();
  }
}

/**
 * Follow a take until it is done or failed; resolves with the final take object.
 * A stream that ends without a final event (a server restart, a proxy timeout) is
 * reopened after a GET says the take is still going.
 */
export async function followTake(id: string, handlers: ProgressHandlers, signal?: AbortSignal, fetchFn: typeof fetch = fetch): Promise<Take> {
  for (let attempt = 0; ; attempt++) {
    const final = await readStream(id, handlers, signal, fetchFn);
    if (final) return final;
    const take = await fetchTake(id, fetchFn);
    if (finished(take) || attempt >= 20) return take;
    await new Promise((r) => setTimeout(r, Math.min(5000, 500 * (attempt + 1))));
  }
}
