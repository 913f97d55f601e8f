import { describe, expect, it } from "vitest";
import { Mannequin } from "../src/mannequin";
import { parseMotion } from "../src/motionJson";
import { samplePose } from "../src/player";
import { canonicalSkeleton as sk } from "../src/skeleton";
import { axisAngle, motionDoc, type Quat } from "./helpers";

type V3 = [number, number, number];

function qmul(a: Quat, b: Quat): Quat {
  const [ax, ay, az, aw] = a;
  const [bx, by, bz, bw] = b;
  return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz];
}

function rotate(q: Quat, v: V3): V3 {
  const r = qmul(qmul(q, [v[0], v[1], v[2], 0]), [-q[0], -q[1], -q[2], q[3]]);
  return [r[0], r[1], r[2]];
}

/** Forward kinematics straight from the contract, independent of three.js. */
function fk(root: V3, local: (j: number) => Quat): V3[] {
  const glob: Quat[] = [];
  const pos: V3[] = [];
  sk.joints.forEach((j, i) => {
    if (j.parent < 0) {
      glob[i] = local(i);
      pos[i] = root;
    } else {
      const pg = glob[j.parent] as Quat;
      glob[i] = qmul(pg, local(i));
      const d = rotate(pg, [...j.offset]);
      const pp = pos[j.parent] as V3;
      pos[i] = [pp[0] + d[0], pp[1] + d[1], pp[2] + d[2]];
    }
  });
  return pos;
}

function close(a: readonly number[] | null, b: readonly number[], eps = 1e-3): void {
  expect(a).not.toBeNull();
  (a as number[]).forEach((v, k) => expect(Math.abs(v - (b[k] as number))).toBeLessThan(eps));
}

describe("Mannequin", () => {
  it("stands in a T-pose at rest: left = +X, up = +Y, forward = +Z", () => {
    const m = new Mannequin(sk);
    const at = (n: string) => m.jointWorldPosition(n) as V3;
    expect(at("Hips")).toEqual([0, 95, 0]);
    expect(at("LeftHand")[0]).toBeGreaterThan(60);
    expect(at("RightHand")[0]).toBeLessThan(-60);
    expect(Math.abs(at("LeftHand")[1] - at("LeftArm")[1])).toBeLessThan(1e-9);
    expect(at("Head")[1]).toBeGreaterThan(at("Neck")[1]);
    expect(at("LeftFoot")[1]).toBeLessThan(15);
    expect(at("LeftToeBase")[2]).toBeGreaterThan(at("LeftFoot")[2]);
    expect(m.jointWorldPosition("NoSuchJoint")).toBeNull();
    expect(m.skeleton.bones.length).toBe(sk.joints.length);
  });

  it("poses bones like the contract's forward kinematics", () => {
    const pose = (t: number, joint: string): Quat => {
      const i = sk.index.get(joint) as number;
      const axis: V3 = [Math.sin(i), Math.cos(i * 1.3), Math.sin(i * 0.7 + 1)];
      const n = Math.hypot(...axis);
      return axisAngle([axis[0] / n, axis[1] / n, axis[2] / n], 0.3 + 0.05 * t);
    };
    const rootAt = (t: number): V3 => [10 + t, 90, -5 * t];
    const motion = parseMotion(motionDoc(4, pose, rootAt), sk);
    const m = new Mannequin(sk);
    const root = new Float32Array(3);
    const quats = new Float32Array(motion.numJoints * 4);
    samplePose(motion, 2 / 30, root, quats);
    m.setPose(root, quats);
    const want = fk(rootAt(2), (i) => pose(2, sk.joints[i]?.name ?? ""));
    sk.joints.forEach((j, i) => close(m.jointWorldPosition(j.name), want[i] as V3));
    // End sites: the index fingertip lies one end-site offset beyond its last joint.
    const tipJoint = sk.joints[sk.index.get("RightHandIndex3") as number];
    const site = tipJoint?.endSite as V3;
    expect(site).toBeTruthy();
    let q: Quat = [0, 0, 0, 1];
    for (let j = tipJoint; j; j = sk.joints[j.parent]) {
      q = qmul(pose(2, j.name), q);
      if (j.parent < 0) break;
    }
    const off = rotate(q, site);
    const base = want[tipJoint?.index as number] as V3;
    close(m.jointWorldPosition("RightHandIndex3:end"), [base[0] + off[0], base[1] + off[1], base[2] + off[2]]);
    expect(m.jointWorldPosition("Hips:end")).toBeNull();
    expect(m.jointWorldPosition("Nope:end")).toBeNull();
    // and back to rest
    m.restPose();
    close(m.jointWorldPosition("Hips"), [0, 95, 0]);
  });
});
