/**
 * Camera framing that fits a motion: the box its joints sweep over the clip, and a camera
 * placement that shows that box inside the part of the stage not covered by overlays.
 */
import * as THREE from "three";
import type { Mannequin } from "./mannequin";
import type { Motion } from "./motionJson";
import { samplePose } from "./player";

/** Pixels of the stage covered by overlays (title, info card, controls). */
export interface Insets {
  readonly top: number;
  readonly right: number;
  readonly bottom: number;
  readonly left: number;
}

export const NO_INSETS: Insets = { top: 0, right: 0, bottom: 0, left: 0 };

/** Hips and everything above them: what a gesture is about. */
export const isUpperBody = (joint: string): boolean => !/(UpLeg|Leg|Foot|ToeBase)$/.test(joint);

/**
 * Box of the joints and end sites (fingertips, head top) that `include` accepts, over
 * `samples` evenly spaced times of the clip. x and z are relative to the root's ground
 * position at each time (the camera follows the root), y is height above the floor.
 * Poses `mannequin` while it works: load or pose it again afterwards.
 */
export function motionBox(motion: Motion, mannequin: Mannequin, include: (joint: string) => boolean = () => true, samples = 24): THREE.Box3 {
  const box = new THREE.Box3();
  const root = new Float32Array(3);
  const quats = new Float32Array(motion.numJoints * 4);
  const names = mannequin.def.joints.filter((j) => include(j.name)).flatMap((j) => (j.endSite ? [j.name, `${j.name}:end`] : [j.name]));
  const p = new THREE.Vector3();
  const n = Math.max(1, Math.min(samples, motion.numFrames));
  for (let k = 0; k < n; k++) {
    samplePose(motion, n === 1 ? 0 : (motion.duration * k) / (n - 1), root, quats);
    mannequin.setPose(root, quats);
    for (const name of names) {
      const w = mannequin.jointWorldPosition(name);
      if (w) box.expandByPoint(p.set(w[0] - (root[0] as number), w[1], w[2] - (root[2] as number)));
    }
  }
  return box;
}

export interface CameraFit {
  readonly target: THREE.Vector3;
  readonly position: THREE.Vector3;
}

export interface FitOptions {
  /** Vertical field of view, degrees. */
  readonly fov: number;
  /** Stage size in CSS pixels. */
  readonly width: number;
  readonly height: number;
  /** Unit vector from the target towards the camera. */
  readonly direction: THREE.Vector3;
  readonly insets?: Insets;
  /** Room around the box, as a factor (1.15 = 15 % more). */
  readonly margin?: number;
  /** Never closer than this (cm), so a still hand isn't filling the screen. */
  readonly minDistance?: number;
}

/**
 * Camera target and position that show `box` from `direction`, centred in the stage area
 * left free by `insets`. The box is padded by a body part's thickness (≈ 12 cm).
 */
export function fitBox(box: THREE.Box3, o: FitOptions): CameraFit {
  const ins = o.insets ?? NO_INSETS;
  const margin = o.margin ?? 1.15;
  const padded = box.clone().expandByScalar(12);
  const centre = padded.getCenter(new THREE.Vector3());
  const size = padded.getSize(new THREE.Vector3());
  const freeW = Math.max(40, o.width - ins.left - ins.right);
  const freeH = Math.max(40, o.height - ins.top - ins.bottom);
  const tanV = Math.tan(THREE.MathUtils.degToRad(o.fov) / 2);
  const aspect = o.width / Math.max(1, o.height);
  const dir = o.direction.clone().normalize();
  // Width across the view: the box's extent perpendicular to the view direction, seen from the side of it.
  const across = Math.abs(dir.z) * size.x + Math.abs(dir.x) * size.z;
  const deep = Math.abs(dir.z) * size.z + Math.abs(dir.x) * size.x;
  const dV = ((size.y / 2) * margin) / (tanV * (freeH / o.height));
  const dH = ((across / 2) * margin) / (tanV * aspect * (freeW / o.width));
  const distance = Math.max(dV, dH, o.minDistance ?? 0) + deep / 2;
  // Shift the target so the box centre lands in the middle of the free area.
  const perPixel = (2 * distance * tanV) / o.height;
  const up = new THREE.Vector3(0, 1, 0);
  const right = new THREE.Vector3().crossVectors(up, dir).normalize();
  const camUp = new THREE.Vector3().crossVectors(dir, right).normalize();
  const dx = (ins.left - ins.right) / 2; // free area centre minus stage centre, px (right = +)
  const dy = (ins.top - ins.bottom) / 2; // px (down = +)
  const target = centre
    .clone()
    .addScaledVector(right, -dx * perPixel)
    .addScaledVector(camUp, dy * perPixel);
  return { target, position: target.clone().addScaledVector(dir, distance) };
}
