/**
 * The canonical skeleton (shared/skeleton.json), typed and indexed.
 *
 * Joints are listed parent-before-child; `offset` is the rest position relative to the
 * parent in cm (the root's offset is its rest world position). The rest pose is a T-pose
 * whose joint frames are all aligned with the world, so a joint's world rotation is the
 * product of local rotations down the chain.
 */
import skeletonDoc from "@shared/skeleton.json";
import { FPS } from "./constants";

export type Vec3 = readonly [number, number, number];

export interface JointDef {
  readonly name: string;
  readonly index: number;
  /** Index of the parent joint, -1 for the root. */
  readonly parent: number;
  readonly offset: Vec3;
  readonly endSite: Vec3 | null;
}

export interface SkeletonDef {
  readonly name: string;
  readonly fps: number;
  readonly joints: readonly JointDef[];
  /** Joint index by name. */
  readonly index: ReadonlyMap<string, number>;
  /** Indices of the children of each joint. */
  readonly children: readonly (readonly number[])[];
}

function isRecord(v: unknown): v is Record<string, unknown> {
  return typeof v === "object" && v !== null && !Array.isArray(v);
}

function readVec3(v: unknown, what: string): Vec3 {
  if (!Array.isArray(v) || v.length !== 3 || !v.every((x) => typeof x === "number" && Number.isFinite(x))) {
    throw new Error(`${what} must be an array of 3 finite numbers`);
  }
  return [v[0] as number, v[1] as number, v[2] as number];
}

/** Validate a skeleton document (the shape of shared/skeleton.json). */
export function parseSkeleton(doc: unknown): SkeletonDef {
  if (!isRecord(doc) || !Array.isArray(doc.joints)) throw new Error("skeleton: expected an object with a joints array");
  const index = new Map<string, number>();
  const joints: JointDef[] = [];
  doc.joints.forEach((raw: unknown, i: number) => {
    if (!isRecord(raw) || typeof raw.name !== "string") throw new Error(`skeleton: joint ${i} has no name`);
    const name = raw.name;
    if (index.has(name)) throw new Error(`skeleton: duplicate joint ${name}`);
    let parent = -1;
    if (raw.parent !== null && raw.parent !== undefined) {
      if (typeof raw.parent !== "string") throw new Error(`skeleton: joint ${name} has a bad parent`);
      const p = index.get(raw.parent);
      if (p === undefined) throw new Error(`skeleton: parent ${raw.parent} of ${name} must come before it`);
      parent = p;
    } else if (i !== 0) {
      throw new Error(`skeleton: only the first joint may be the root (${name})`);
    }
    const endSite = raw.end_site === undefined || raw.end_site === null ? null : readVec3(raw.end_site, `${name}.end_site`);
    joints.push({ name, index: i, parent, offset: readVec3(raw.offset, `${name}.offset`), endSite });
    index.set(name, i);
  });
  if (joints.length === 0) throw new Error("skeleton: no joints");
  const children: number[][] = joints.map(() => []);
  for (const j of joints) if (j.parent >= 0) children[j.parent]?.push(j.index);
  return {
    name: typeof doc.name === "string" ? doc.name : "skeleton",
    fps: typeof doc.fps === "number" ? doc.fps : FPS,
    joints,
    index,
    children,
  };
}

/** The canonical skeleton, bundled at build time. */
export const canonicalSkeleton: SkeletonDef = parseSkeleton(skeletonDoc);
