/** The takes API (/api/takes): speech in, a take with motion out (see notes in frontend/README.md). */
import { ApiError, errorMessage } from "./api";
import { FPS, GAMMA_RANGE } from "./constants";

export type TakeStatus = "queued" | "running" | "done" | "failed";
const STATUSES: readonly TakeStatus[] = ["queued", "running", "done", "failed"];

export interface Take {
  readonly id: string;
  readonly status: TakeStatus;
  readonly stage: string | null;
  /** Fraction of the whole job done, [0, 1]. */
  readonly progress: number;
  readonly error: string | null;
  readonly created: string;
  readonly finished: string | null;
  readonly filename: string;
  readonly duration: number | null;
  readonly frames: number | null;
  readonly fps: number;
  readonly style: string;
  readonly transcript: string | null;
  readonly gammaRequested: number | null;
  /** The gamma used (the automatic one when none was asked for). */
  readonly gamma: number | null;
  readonly invertedPrompt: string | null;
  readonly seed: number;
  readonly words: number | null;
  readonly segments: number | null;
}

export const TAKE_ID = /^t_[0-9a-z_]{6,40}$/;
export { GAMMA_RANGE };

function rec(v: unknown): Record<string, unknown> | null {
  return typeof v === "object" && v !== null && !Array.isArray(v) ? (v as Record<string, unknown>) : null;
}
const numOrNull = (v: unknown): number | null => (typeof v === "number" && Number.isFinite(v) ? v : null);
const strOrNull = (v: unknown): string | null => (typeof v === "string" ? v : null);

/** Validate one take object; null when it has no usable id or status. */
export function parseTake(raw: unknown): Take | null {
  const r = rec(raw);
  if (!r || typeof r.id !== "string" || !TAKE_ID.test(r.id)) return null;
  const status = STATUSES.find((s) => s === r.status);
  if (!status) return null;
  const progress = numOrNull(r.progress) ?? (status === "done" ? 1 : 0);
  return {
    id: r.id,
    status,
    stage: strOrNull(r.stage),
    progress: Math.min(1, Math.max(0, progress)),
    error: strOrNull(r.error),
    created: strOrNull(r.created) ?? "",
    finished: strOrNull(r.finished),
    filename: strOrNull(r.filename) ?? "speech",
    duration: numOrNull(r.duration),
    frames: numOrNull(r.frames),
    fps: numOrNull(r.fps) ?? FPS,
    style: strOrNull(r.style) ?? "",
    transcript: strOrNull(r.transcript),
    gammaRequested: numOrNull(r.gamma_requested),
    gamma: numOrNull(r.gamma),
    invertedPrompt: strOrNull(r.inverted_prompt),
    seed: numOrNull(r.seed) ?? 0,
    words: numOrNull(r.words),
    segments: numOrNull(r.segments),
  };
}

/** `{"takes": [...]}`: the well-formed takes, in the server's order (newest first). */
export function parseTakeList(body: unknown): Take[] {
  const list = rec(body)?.takes;
  if (!Array.isArray(list)) throw new ApiError(0, "/api/takes did not return {takes: [...]}");
  return list.flatMap((t: unknown) => {
    const take = parseTake(t);
    return take ? [take] : [];
  });
}

export interface TakeRequest {
  readonly audio: Blob;
  readonly filename: string;
  readonly style?: string;
  readonly transcript?: string;
  /** null or absent: automatic. */
  readonly gamma?: number | null;
  readonly seed?: number;
}

/** The multipart form of POST /api/takes (empty optional fields are left out). */
export function takeForm(req: TakeRequest): FormData {
  const form = new FormData();
  form.append("audio", req.audio, req.filename);
  if (req.style?.trim()) form.append("style", req.style.trim());
  if (req.transcript?.trim()) form.append("transcript", req.transcript.trim());
  if (req.gamma !== undefined && req.gamma !== null) {
    form.append("gamma", String(Math.min(GAMMA_RANGE.max, Math.max(GAMMA_RANGE.min, req.gamma))));
  }
  if (req.seed !== undefined) form.append("seed", String(Math.trunc(req.seed)));
  return form;
}

type FetchFn = typeof fetch;

async function send(url: string, init: RequestInit | undefined, fetchFn: FetchFn): Promise<Response> {
  const res = await fetchFn(url, init);
  if (!res.ok) {
    const retry = res.headers.get("Retry-After");
    const msg = await errorMessage(res);
    throw new ApiError(res.status, res.status === 503 && retry ? `${msg} (try again in ${retry} s)` : msg);
  }
  return res;
}

function takeOrThrow(body: unknown): Take {
  const take = parseTake(body);
  if (!take) throw new ApiError(0, "the server sent a malformed take");
  return take;
}

export const takeUrl = (id: string, part: "" | "/motion" | "/bvh" | "/glb" | "/audio" | "/events" = ""): string => `/api/takes/${encodeURIComponent(id)}${part}`;

/** The take as GLB on a bundled character (its id) or, with "canonical", the canonical skeleton. */
export const takeGlbUrl = (id: string, avatar: string): string => `${takeUrl(id, "/glb")}?avatar=${encodeURIComponent(avatar)}`;

export async function createTake(req: TakeRequest, fetchFn: FetchFn = fetch): Promise<Take> {
  const res = await send("/api/takes", { method: "POST", body: takeForm(req) }, fetchFn);
  return takeOrThrow(await res.json());
}

export async function fetchTakes(fetchFn: FetchFn = fetch): Promise<Take[]> {
  return parseTakeList(await (await send("/api/takes", undefined, fetchFn)).json());
}

export async function fetchTake(id: string, fetchFn: FetchFn = fetch): Promise<Take> {
  return takeOrThrow(await (await send(takeUrl(id), undefined, fetchFn)).json());
}

/** The take's motion JSON, not yet validated (see motionJson.parseMotion). */
export async function fetchTakeMotion(id: string, fetchFn: FetchFn = fetch): Promise<unknown> {
  return (await send(takeUrl(id, "/motion"), undefined, fetchFn)).json();
}

/** The decoded speech as the server serves it (16 kHz WAV): the clock of the take's motion. */
export async function fetchTakeAudio(id: string, fetchFn: FetchFn = fetch): Promise<Blob> {
  return (await send(takeUrl(id, "/audio"), undefined, fetchFn)).blob();
}

export async function deleteTake(id: string, fetchFn: FetchFn = fetch): Promise<void> {
  await send(takeUrl(id), { method: "DELETE" }, fetchFn);
}
