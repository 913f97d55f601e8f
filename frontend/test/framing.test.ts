import * as THREE from "three";
import { describe, expect, it } from "vitest";
import { fitBox, isUpperBody, motionBox } from "../src/framing";
import { Mannequin } from "../src/mannequin";
import { parseMotion } from "../src/motionJson";
import { canonicalSkeleton as sk } from "../src/skeleton";
import { motionDoc } from "./helpers";

/** Screen pixel (x right, y down) of a world point seen by a camera at `fit`. */
function project(fit: ReturnType<typeof fitBox>, w: number, h: number, p: THREE.Vector3): [number, number] {
  const cam = new THREE.PerspectiveCamera(40, w / h, 1, 10000);
  cam.position.copy(fit.position);
  cam.lookAt(fit.target);
  cam.updateMatrixWorld(true);
  const n = p.clone().project(cam);
  return [((n.x + 1) / 2) * w, ((1 - n.y) / 2) * h];
}

function corners(b: THREE.Box3): THREE.Vector3[] {
  return [0, 1, 2, 3, 4, 5, 6, 7].map((i) => new THREE.Vector3(i & 1 ? b.max.x : b.min.x, i & 2 ? b.max.y : b.min.y, i & 4 ? b.max.z : b.min.z));
}

describe("framing", () => {
  it("keeps a box inside the stage area the overlays leave free", () => {
    const box = new THREE.Box3(new THREE.Vector3(-40, 80, -20), new THREE.Vector3(60, 200, 30));
    const [w, h] = [980, 800];
    const insets = { top: 50, right: 360, bottom: 70, left: 0 };
    const direction = new THREE.Vector3(55, 12, 190).normalize();
    const fit = fitBox(box, { fov: 40, width: w, height: h, direction, insets });
    for (const c of corners(box)) {
      const [x, y] = project(fit, w, h, c);
      expect(x).toBeGreaterThan(insets.left);
      expect(x).toBeLessThan(w - insets.right);
      expect(y).toBeGreaterThan(insets.top);
      expect(y).toBeLessThan(h - insets.bottom);
    }
    // Without the card the box is centred, and no farther away.
    const plain = fitBox(box, { fov: 40, width: w, height: h, direction });
    const [cx] = project(plain, w, h, box.getCenter(new THREE.Vector3()));
    expect(Math.abs(cx - w / 2)).toBeLessThan(2);
    expect(plain.position.distanceTo(plain.target)).toBeLessThanOrEqual(fit.position.distanceTo(fit.target) + 1e-6);
    // A minimum distance holds.
    const tiny = new THREE.Box3(new THREE.Vector3(0, 100, 0), new THREE.Vector3(1, 101, 1));
    const near = fitBox(tiny, { fov: 40, width: w, height: h, direction, minDistance: 150 });
    expect(near.position.distanceTo(near.target)).toBeGreaterThanOrEqual(150);
  });

  it("measures the upper body over the clip, relative to the root", () => {
    const walk = parseMotion(motionDoc(5, undefined, (t) => [100 + 10 * t, 95, 0]), sk);
    const box = motionBox(walk, new Mannequin(sk), isUpperBody);
    // A rest (T-) pose: hips up to the head; arms out; the root's travel doesn't widen it.
    expect(box.min.y).toBeCloseTo(95, 0);
    expect(box.max.y).toBeGreaterThan(150);
    expect(box.max.x).toBeGreaterThan(60);
    expect(box.min.x).toBeLessThan(-60);
    expect(box.max.x + box.min.x).toBeCloseTo(0, 0);
    expect(isUpperBody("LeftUpLeg")).toBe(false);
    expect(isUpperBody("RightHandIndex3")).toBe(true);
  });
});
