import * as THREE from "three";
import { describe, expect, it } from "vitest";
import { alignRotation, Avatar, canonicalBoneName, mapBones } from "../src/avatar";
import { Mannequin } from "../src/mannequin";
import { canonicalSkeleton as sk } from "../src/skeleton";
import { axisAngle, type Quat } from "./helpers";

describe("GLB bone names", () => {
  it("maps Mixamo names with and without the mixamorig: prefix", () => {
    expect(canonicalBoneName("mixamorig:Hips", sk.index)).toBe("Hips");
    expect(canonicalBoneName("mixamorigLeftHandIndex3", sk.index)).toBe("LeftHandIndex3"); // GLTFLoader drops the ':'
    expect(canonicalBoneName("mixamorig1:RightForeArm", sk.index)).toBe("RightForeArm");
    expect(canonicalBoneName("Spine2", sk.index)).toBe("Spine2");
    expect(canonicalBoneName("mixamorig:HeadTop_End", sk.index)).toBeNull();
    expect(canonicalBoneName("Armature", sk.index)).toBeNull();
    expect(canonicalBoneName("hips", sk.index)).toBeNull(); // names are case-sensitive, as Mixamo's are
  });

  it("maps a hierarchy and lists what is missing", () => {
    const root = new THREE.Group();
    const hips = new THREE.Bone();
    hips.name = "mixamorig:Hips";
    const spine = new THREE.Bone();
    spine.name = "mixamorigSpine";
    const dup = new THREE.Bone();
    dup.name = "Spine";
    root.add(hips);
    hips.add(spine);
    spine.add(dup);
    const map = mapBones(root, sk);
    expect(map.byJoint.get("Hips")).toBe(hips);
    expect(map.byJoint.get("Spine")).toBe(spine);
    expect(map.missing).toContain("LeftHand");
    expect(map.missing).not.toContain("Hips");
    expect(map.missing.length).toBe(sk.joints.length - 2);
  });
});

describe("alignRotation", () => {
  it("turns one frame onto another", () => {
    const q = new THREE.Quaternion().setFromEuler(new THREE.Euler(0.3, -1.1, 2.0));
    const a1 = new THREE.Vector3(1, 0.2, 0), a2 = new THREE.Vector3(0, 1, 0.4);
    const r = alignRotation(a1, a1.clone().applyQuaternion(q), a2, a2.clone().applyQuaternion(q));
    expect(Math.abs(r.dot(q))).toBeCloseTo(1, 9);
    // Collinear second pair: shortest arc of the first.
    const s = alignRotation(new THREE.Vector3(1, 0, 0), new THREE.Vector3(0, 1, 0), new THREE.Vector3(2, 0, 0), new THREE.Vector3(0, 3, 0));
    expect(new THREE.Vector3(1, 0, 0).applyQuaternion(s).distanceTo(new THREE.Vector3(0, 1, 0))).toBeLessThan(1e-9);
  });
});

/**
 * A Mixamo-like rig built like an exporter would: metres, a rotated and scaled Armature, every
 * bone's bind frame turned arbitrarily (Mixamo's bones point along local +Y, not world axes),
 * the arms in an A-pose, and extra end bones. Built from the canonical rest positions.
 */
function mixamoLikeRig(armDrop: number): { scene: THREE.Group; prefixOf: (name: string) => string } {
  const scene = new THREE.Group();
  const armature = new THREE.Object3D();
  armature.name = "Armature";
  armature.rotation.x = Math.PI / 2; // a Z-up export, turned upright by its Armature
  armature.scale.setScalar(0.01);
  armature.updateMatrix();
  scene.add(armature);
  const fix = new THREE.Object3D(); // undo the Armature turn so canonical positions apply in its children
  fix.rotation.x = -Math.PI / 2;
  armature.add(fix);

  // World rest positions (cm), A-pose arms: each arm's subtree turned down about the shoulder.
  const worldRest: THREE.Vector3[] = [];
  const drop = (side: string) => new THREE.Quaternion().setFromAxisAngle(new THREE.Vector3(0, 0, 1), side === "Left" ? -armDrop : armDrop);
  sk.joints.forEach((j, i) => {
    const p = j.parent >= 0 ? (worldRest[j.parent] as THREE.Vector3).clone().add(new THREE.Vector3(...j.offset)) : new THREE.Vector3(...j.offset);
    worldRest[i] = p;
  });
  for (const side of ["Left", "Right"]) {
    const pivot = (worldRest[sk.index.get(`${side}Arm`) as number] as THREE.Vector3).clone();
    sk.joints.forEach((j, i) => {
      if (j.name.startsWith(`${side}ForeArm`) || j.name.startsWith(`${side}Hand`)) {
        (worldRest[i] as THREE.Vector3).sub(pivot).applyQuaternion(drop(side)).add(pivot);
      }
    });
  }
  // Arbitrary bind orientations, deterministic.
  const bindWorld = sk.joints.map((_, i) => new THREE.Quaternion().setFromEuler(new THREE.Euler(0.7 * i, 1.3 - 0.4 * i, 0.2 * i * i)));
  const prefixOf = (name: string) => (name.length % 2 ? `mixamorig:${name}` : `mixamorig${name}`);
  const bones: THREE.Bone[] = [];
  sk.joints.forEach((j, i) => {
    const b = new THREE.Bone();
    b.name = prefixOf(j.name);
    const parentPos = j.parent >= 0 ? (worldRest[j.parent] as THREE.Vector3) : new THREE.Vector3();
    const parentQ = j.parent >= 0 ? (bindWorld[j.parent] as THREE.Quaternion) : new THREE.Quaternion();
    b.position.copy((worldRest[i] as THREE.Vector3).clone().sub(parentPos).applyQuaternion(parentQ.clone().invert()));
    b.quaternion.copy(parentQ.clone().invert().multiply(bindWorld[i] as THREE.Quaternion));
    (j.parent >= 0 ? (bones[j.parent] as THREE.Bone) : fix).add(b);
    bones.push(b);
    if (j.endSite) {
      const end = new THREE.Bone();
      end.name = `${b.name}_End`;
      const side = /^(Left|Right)(ForeArm|Hand)/.exec(j.name)?.[1];
      const dir = new THREE.Vector3(...j.endSite);
      if (side) dir.applyQuaternion(drop(side));
      end.position.copy(dir.applyQuaternion((bindWorld[i] as THREE.Quaternion).clone().invert()));
      b.add(end);
    }
  });
  return { scene, prefixOf };
}

function mannequinRestY(name: string): number {
  const m = new Mannequin(sk);
  m.restPose();
  return (m.jointWorldPosition(name) as [number, number, number])[1];
}
const mannequinRestTipY = () => mannequinRestY("LeftHandIndex3:end");
const mannequinRestArmY = () => mannequinRestY("LeftArm");

describe("Avatar", () => {
  const pose = (t: number, name: string): Quat => {
    if (name === "LeftArm") return axisAngle([0, 0, 1], 0.9 * Math.sin(t + 1));
    if (name === "RightForeArm") return axisAngle([0, 1, 0], -1.1);
    if (name === "Spine1") return axisAngle([1, 0, 0], 0.3);
    if (name === "RightHandIndex1") return axisAngle([0, 0, 1], -1.2);
    if (name === "Hips") return axisAngle([0, 1, 0], 0.5);
    return [0, 0, 0, 1];
  };

  it("plays canonical rotations on a rig with other bind frames, an A-pose and other units", () => {
    const { scene, prefixOf } = mixamoLikeRig(0.7);
    const avatar = new Avatar(scene, sk, 120);
    expect(avatar.mappedJoints).toBe(sk.joints.length);
    const mannequin = new Mannequin(sk);
    const root = [10, 90, -5];
    const quats = sk.joints.flatMap((j) => pose(0.4, j.name));
    mannequin.setPose(root, quats);
    avatar.setPose(root, quats);

    const avatarPos = (name: string) => {
      const node = scene.getObjectByName(prefixOf(name));
      if (!node) throw new Error(name);
      return node.getWorldPosition(new THREE.Vector3());
    };
    // Same height (scaled from the hips), same place relative to the offset, every joint.
    let worst = 0;
    for (const j of sk.joints) {
      const m = new THREE.Vector3(...(mannequin.jointWorldPosition(j.name) as [number, number, number]));
      const a = avatarPos(j.name).sub(new THREE.Vector3(120, 0, 0));
      worst = Math.max(worst, a.distanceTo(m));
    }
    expect(worst).toBeLessThan(1e-3);
    // The A-pose was corrected: at rest the arms are level, as in the canonical T-pose.
    avatar.setPose([0, 95, 0], sk.joints.flatMap(() => [0, 0, 0, 1]));
    const arm = avatarPos("LeftArm"), hand = avatarPos("LeftHand");
    expect(Math.abs(hand.y - arm.y)).toBeLessThan(1e-3);
    // Fingertip end bones too (the leaf joints' corrections come from them).
    const tip = scene.getObjectByName(`${prefixOf("LeftHandIndex3")}_End`)?.getWorldPosition(new THREE.Vector3());
    expect(Math.abs((tip?.y ?? 0) - arm.y - (mannequinRestTipY() - mannequinRestArmY()))).toBeLessThan(1e-3);
  });

  it("refuses a model without Mixamo names", () => {
    const scene = new THREE.Group();
    const b = new THREE.Bone();
    b.name = "Bone001";
    scene.add(b);
    expect(() => new Avatar(scene, sk)).toThrow(/Hips/);
  });
});
