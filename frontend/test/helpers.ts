import { canonicalSkeleton } from "../src/skeleton";

export type Quat = [number, number, number, number];

/** Unit quaternion for `angle` radians about a unit axis. */
export function axisAngle(axis: [number, number, number], angle: number): Quat {
  const s = Math.sin(angle / 2);
  return [axis[0] * s, axis[1] * s, axis[2] * s, Math.cos(angle / 2)];
}

/** A valid motion document on the canonical skeleton; `pose(t, joint)` gives each quaternion. */
export function motionDoc(
  numFrames: number,
  pose: (t: number, joint: string) => Quat = () => [0, 0, 0, 1],
  root: (t: number) => [number, number, number] = () => [0, 95, 0],
): Record<string, unknown> {
  const joints = canonicalSkeleton.joints.map((j) => j.name);
  return {
    format: "gesticulate-motion",
    version: 1,
    fps: 30,
    skeleton: "gesticulate-canonical",
    joints,
    frames: Array.from({ length: numFrames }, (_, t) => ({ root: root(t), q: joints.map((n) => pose(t, n)) })),
  };
}
