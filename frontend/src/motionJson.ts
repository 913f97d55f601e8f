/**
 * Parse and validate motion JSON (shared/motion.schema.json) into flat typed arrays.
 *
 * Rotations are stored in *skeleton* joint order, whatever order the file lists its
 * joints in; skeleton joints the file does not mention keep the identity rotation.
 */
import type { SkeletonDef } from "./skeleton";

export interface Word {
  readonly word: string;
  readonly start: number;
  readonly end: number;
}

export interface Segment {
  readonly unit: string;
  readonly start: number;
  readonly end: number;
  readonly type?: string;
  readonly score?: number;
  readonly word?: string;
}

export interface Motion {
  readonly fps: number;
  readonly numFrames: number;
  readonly numJoints: number;
  /** Seconds from the first to the last frame: frame i is shown at i / fps. */
  readonly duration: number;
  readonly skeletonName: string;
  /** Root (Hips) world position per frame, cm: numFrames * 3. */
  readonly root: Float32Array;
  /** Local rotation per frame and skeleton joint, unit quaternion xyzw: numFrames * numJoints * 4. */
  readonly rotations: Float32Array;
  readonly words: readonly Word[];
  readonly segments: readonly Segment[];
  readonly gamma: number | null;
  readonly meta: Readonly<Record<string, unknown>>;
}

/** A motion document that does not follow the schema; `path` says where (e.g. `frames[3].q[7]`). */
export class MotionFormatError extends Error {
  constructor(
    readonly path: string,
    message: string,
  ) {
    super(path ? `${path}: ${message}` : message);
    this.name = "MotionFormatError";
  }
}

function isRecord(v: unknown): v is Record<string, unknown> {
  return typeof v === "object" && v !== null && !Array.isArray(v);
}

function isFiniteNumber(v: unknown): v is number {
  return typeof v === "number" && Number.isFinite(v);
}

function numbers(v: unknown, n: number, path: string): readonly number[] {
  if (!Array.isArray(v) || v.length !== n) throw new MotionFormatError(path, `expected an array of ${n} numbers`);
  for (let k = 0; k < n; k++) {
    if (!isFiniteNumber(v[k])) throw new MotionFormatError(`${path}[${k}]`, "expected a finite number");
  }
  return v as number[];
}

function parseWords(v: unknown): Word[] {
  if (v === undefined || v === null) return [];
  if (!Array.isArray(v)) throw new MotionFormatError("words", "expected an array");
  return v.map((w: unknown, i) => {
    if (!isRecord(w) || typeof w.word !== "string" || !isFiniteNumber(w.start) || !isFiniteNumber(w.end)) {
      throw new MotionFormatError(`words[${i}]`, "expected {word: string, start: number, end: number}");
    }
    return { word: w.word, start: w.start, end: w.end };
  });
}

function parseSegments(v: unknown): Segment[] {
  if (v === undefined || v === null) return [];
  if (!Array.isArray(v)) throw new MotionFormatError("segments", "expected an array");
  return v.map((s: unknown, i) => {
    if (!isRecord(s) || typeof s.unit !== "string" || !isFiniteNumber(s.start) || !isFiniteNumber(s.end)) {
      throw new MotionFormatError(`segments[${i}]`, "expected {unit: string, start: number, end: number, ...}");
    }
    return {
      unit: s.unit,
      start: s.start,
      end: s.end,
      ...(typeof s.type === "string" ? { type: s.type } : {}),
      ...(isFiniteNumber(s.score) ? { score: s.score } : {}),
      ...(typeof s.word === "string" ? { word: s.word } : {}),
    };
  });
}

/** Validate `doc` (already JSON-decoded) against the motion schema and the skeleton. */
export function parseMotion(doc: unknown, skeleton: SkeletonDef): Motion {
  if (!isRecord(doc)) throw new MotionFormatError("", "motion must be a JSON object");
  if (doc.format !== "gesticulate-motion") {
    throw new MotionFormatError("format", `expected "gesticulate-motion", got ${JSON.stringify(doc.format)}`);
  }
  if (doc.version !== 1) throw new MotionFormatError("version", `unsupported version ${JSON.stringify(doc.version)} (expected 1)`);
  if (!isFiniteNumber(doc.fps) || doc.fps <= 0) throw new MotionFormatError("fps", "expected a positive number");
  if (typeof doc.skeleton !== "string") throw new MotionFormatError("skeleton", "expected a skeleton name");
  const fps = doc.fps;

  if (!Array.isArray(doc.joints) || doc.joints.length === 0) {
    throw new MotionFormatError("joints", "expected a non-empty array of joint names");
  }
  const seen = new Set<string>();
  const jointMap: number[] = doc.joints.map((name: unknown, k) => {
    if (typeof name !== "string") throw new MotionFormatError(`joints[${k}]`, "expected a string");
    if (seen.has(name)) throw new MotionFormatError(`joints[${k}]`, `duplicate joint ${name}`);
    seen.add(name);
    const j = skeleton.index.get(name);
    if (j === undefined) {
      throw new MotionFormatError(`joints[${k}]`, `unknown joint "${name}" (not in skeleton ${skeleton.name})`);
    }
    return j;
  });

  if (!Array.isArray(doc.frames) || doc.frames.length === 0) {
    throw new MotionFormatError("frames", "expected a non-empty array of frames");
  }
  const numFrames = doc.frames.length;
  const numJoints = skeleton.joints.length;
  const root = new Float32Array(numFrames * 3);
  const rotations = new Float32Array(numFrames * numJoints * 4);
  for (let t = 0; t < numFrames; t++) {
    for (let j = 0; j < numJoints; j++) rotations[(t * numJoints + j) * 4 + 3] = 1;
  }

  doc.frames.forEach((frame: unknown, t) => {
    const fp = `frames[${t}]`;
    if (!isRecord(frame)) throw new MotionFormatError(fp, "expected {root, q}");
    const r = numbers(frame.root, 3, `${fp}.root`);
    root.set(r, t * 3);
    if (!Array.isArray(frame.q) || frame.q.length !== jointMap.length) {
      throw new MotionFormatError(`${fp}.q`, `expected ${jointMap.length} quaternions (one per listed joint)`);
    }
    frame.q.forEach((qv: unknown, k) => {
      const q = numbers(qv, 4, `${fp}.q[${k}]`);
      const [x, y, z, w] = q as [number, number, number, number];
      const norm = Math.hypot(x, y, z, w);
      if (norm < 1e-6) throw new MotionFormatError(`${fp}.q[${k}]`, "zero-length quaternion");
      // Keep each joint's track on one hemisphere so interpolation never takes the long way round.
      let s = 1 / norm;
      const o = (t * numJoints + (jointMap[k] as number)) * 4;
      if (t > 0) {
        const p = o - numJoints * 4;
        const dot = x * (rotations[p] as number) + y * (rotations[p + 1] as number) + z * (rotations[p + 2] as number) + w * (rotations[p + 3] as number);
        if (dot < 0) s = -s;
      }
      rotations[o] = x * s;
      rotations[o + 1] = y * s;
      rotations[o + 2] = z * s;
      rotations[o + 3] = w * s;
    });
  });

  let gamma: number | null = null;
  if (doc.gamma !== undefined && doc.gamma !== null) {
    if (!isFiniteNumber(doc.gamma)) throw new MotionFormatError("gamma", "expected a number or null");
    gamma = doc.gamma;
  }
  if (doc.meta !== undefined && !isRecord(doc.meta)) throw new MotionFormatError("meta", "expected an object");

  return {
    fps,
    numFrames,
    numJoints,
    duration: (numFrames - 1) / fps,
    skeletonName: doc.skeleton,
    root,
    rotations,
    words: parseWords(doc.words),
    segments: parseSegments(doc.segments),
    gamma,
    meta: isRecord(doc.meta) ? doc.meta : {},
  };
}

/** Decode JSON text and validate it; JSON syntax errors become MotionFormatError too. */
export function parseMotionText(text: string, skeleton: SkeletonDef): Motion {
  let doc: unknown;
  try {
    doc = JSON.parse(text);
  } catch (e) {
    throw new MotionFormatError("", `not valid JSON (${e instanceof Error ? e.message : String(e)})`);
  }
  return parseMotion(doc, skeleton);
}
