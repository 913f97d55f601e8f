/** Fetch wrappers for the backend HTTP API (same origin, paths under /api). */
import { parseLibraryList, type LibraryUnit } from "./library";

export interface SampleInfo {
  readonly id: string;
  readonly source: string;
  readonly name: string;
  readonly style: string;
  readonly frames: number;
  readonly fps: number;
  readonly duration: number;
}

export interface Health {
  readonly status: string;
  readonly version: string;
}

/** An HTTP error from the backend, with the server's `detail` message when it sent one. */
export class ApiError extends Error {
  constructor(
    readonly status: number,
    message: string,
  ) {
    super(message);
    this.name = "ApiError";
  }
}

type FetchFn = typeof fetch;

/** The server's `detail` message, or the status line. */
export async function errorMessage(res: Response): Promise<string> {
  const fallback = `${res.status} ${res.statusText}`.trim();
  try {
    const body: unknown = await res.json();
    if (typeof body === "object" && body !== null && "detail" in body) {
      const detail = (body as { detail: unknown }).detail;
      return typeof detail === "string" ? detail : JSON.stringify(detail);
    }
  } catch {
    // not JSON: fall back to the status line
  }
  return fallback;
}

async function getJson(url: string, init: RequestInit | undefined, fetchFn: FetchFn): Promise<unknown> {
  const res = await fetchFn(url, init);
  if (!res.ok) throw new ApiError(res.status, await errorMessage(res));
  return res.json() as Promise<unknown>;
}

function str(v: unknown, fallback = ""): string {
  return typeof v === "string" ? v : typeof v === "number" ? String(v) : fallback;
}

function num(v: unknown): number {
  return typeof v === "number" && Number.isFinite(v) ? v : 0;
}

/** Keep the well-formed entries of a /api/samples answer. */
export function parseSampleList(body: unknown): SampleInfo[] {
  if (!Array.isArray(body)) throw new ApiError(0, "/api/samples did not return a list");
  return body.flatMap((raw: unknown): SampleInfo[] => {
    if (typeof raw !== "object" || raw === null) return [];
    const r = raw as Record<string, unknown>;
    const id = str(r.id);
    if (!id) return [];
    return [{ id, source: str(r.source, "other"), name: str(r.name, id), style: str(r.style), frames: num(r.frames), fps: num(r.fps), duration: num(r.duration) }];
  });
}

export async function fetchHealth(fetchFn: FetchFn = fetch): Promise<Health> {
  const body = (await getJson("/api/health", undefined, fetchFn)) as Partial<Health>;
  return { status: str(body.status), version: str(body.version) };
}

export async function fetchSamples(fetchFn: FetchFn = fetch): Promise<SampleInfo[]> {
  return parseSampleList(await getJson("/api/samples", undefined, fetchFn));
}

/** The sample's motion JSON, not yet validated (see motionJson.parseMotion). */
export async function fetchSampleMotion(id: string, fetchFn: FetchFn = fetch): Promise<unknown> {
  return getJson(`/api/samples/${encodeURIComponent(id)}/motion`, undefined, fetchFn);
}

/** The generator's idle motion (calm, no speech; pipeline/idle.py), not yet validated. */
export async function fetchIdleMotion(fetchFn: FetchFn = fetch): Promise<unknown> {
  return getJson("/api/idle", undefined, fetchFn);
}

/** The gesture library: every semantic gesture unit (see library.ts). */
export async function fetchLibrary(fetchFn: FetchFn = fetch): Promise<LibraryUnit[]> {
  return parseLibraryList(await getJson("/api/library", undefined, fetchFn));
}

/** One library unit's motion JSON, not yet validated (see motionJson.parseMotion). */
export async function fetchLibraryMotion(id: string, fetchFn: FetchFn = fetch): Promise<unknown> {
  return getJson(`/api/library/${encodeURIComponent(id)}`, undefined, fetchFn);
}

/** POST a .bvh file; the backend retargets it to the canonical skeleton and returns motion JSON. */
export async function importBvh(file: Blob, filename = "upload.bvh", fetchFn: FetchFn = fetch): Promise<unknown> {
  const form = new FormData();
  form.append("file", file, filename);
  return getJson("/api/import/bvh", { method: "POST", body: form }, fetchFn);
}
