/**
 * A lit mannequin on the canonical skeleton: a THREE.Bone hierarchy built from
 * skeleton.json, with rigid capsule meshes parented to the bones (no skinning needed:
 * every body part moves with exactly one joint).
 *
 * A segment from joint P to its child C is drawn in P's frame, because P's rotation
 * is what turns the offset P->C. Units are the skeleton's (cm).
 */
import * as THREE from "three";
import type { SkeletonDef, Vec3 } from "./skeleton";

/** How thick a body part is: radius in cm, optional cross-section scale (x, z) for the torso. */
interface PartStyle {
  readonly radius: number;
  /** Fraction of the segment covered, [from, to] (default [0, 1]). */
  readonly span?: readonly [number, number];
  readonly widen?: readonly [number, number];
}

const FINGER = /Hand(Thumb|Index|Middle|Ring|Pinky)(\d)$/;

/** Body-part style for the segment from `parent` to `child` (child "" = the parent's end site). */
function partStyles(parent: string, child: string): PartStyle[] {
  const strip = (n: string) => n.replace(/^(Left|Right)/, "");
  const p = strip(parent);
  const c = strip(child);
  const finger = FINGER.exec(child) ?? (child === "" ? FINGER.exec(parent) : null);
  if (finger) {
    const digit = Number(finger[2]);
    const isThumb = finger[1] === "Thumb";
    if (p === "Hand") return [{ radius: isThumb ? 1.35 : 1.25 }];
    if (child === "") return [{ radius: 0.75 }];
    return [{ radius: digit === 1 ? (isThumb ? 1.15 : 1.0) : 0.85 }];
  }
  switch (c) {
    case "Spine":
      return [{ radius: 12, widen: [1.3, 0.85] }];
    case "Spine1":
      return [{ radius: 11, widen: [1.2, 0.85] }];
    case "Spine2":
      return [{ radius: 11.5, widen: [1.3, 0.9] }];
    case "Neck":
      return [
        { radius: 12, span: [0, 0.3], widen: [1.3, 0.85] },
        { radius: 5, span: [0.5, 1] },
      ];
    case "Head":
      return [{ radius: 4.5 }];
    case "Shoulder":
      return [{ radius: 5.5 }];
    case "Arm":
      return [{ radius: 5 }];
    case "ForeArm":
      return [{ radius: 4.3 }];
    case "Hand":
      return [{ radius: 3.4 }];
    case "UpLeg":
      return [{ radius: 8 }];
    case "Leg":
      return [{ radius: 7 }];
    case "Foot":
      return [{ radius: 5 }];
    case "ToeBase":
      return [{ radius: 4 }];
    case "":
      return p === "ToeBase" ? [{ radius: 3.2 }] : [];
    default:
      return [{ radius: 3 }];
  }
}

const Y_AXIS = new THREE.Vector3(0, 1, 0);

function capsule(from: THREE.Vector3, to: THREE.Vector3, style: PartStyle, material: THREE.Material): THREE.Mesh | null {
  const [a, b] = style.span ?? [0, 1];
  const start = from.clone().lerp(to, a);
  const end = from.clone().lerp(to, b);
  const dir = end.clone().sub(start);
  const length = dir.length();
  if (length < 1e-6) return null;
  const geometry = new THREE.CapsuleGeometry(style.radius, length, 6, 14);
  const mesh = new THREE.Mesh(geometry, material);
  mesh.position.copy(start).lerp(end, 0.5);
  mesh.quaternion.setFromUnitVectors(Y_AXIS, dir.normalize());
  if (style.widen) mesh.scale.set(style.widen[0], 1, style.widen[1]);
  mesh.castShadow = true;
  mesh.receiveShadow = true;
  return mesh;
}

export interface MannequinOptions {
  /** Colour of the centre line; left and right limbs get tinted variants so sides are easy to tell. */
  readonly color?: THREE.ColorRepresentation;
}

export class Mannequin {
  /** Add this to the scene. */
  readonly object = new THREE.Group();
  readonly bones: readonly THREE.Bone[];
  readonly skeleton: THREE.Skeleton;
  readonly def: SkeletonDef;
  private readonly scratch = new THREE.Vector3();

  constructor(def: SkeletonDef, options: MannequinOptions = {}) {
    this.def = def;
    this.object.name = "mannequin";
    const base = new THREE.Color(options.color ?? 0xc9d3df);
    const materials = {
      centre: new THREE.MeshStandardMaterial({ color: base, roughness: 0.55, metalness: 0.05 }),
      left: new THREE.MeshStandardMaterial({ color: base.clone().lerp(new THREE.Color(0xf0a060), 0.35), roughness: 0.55, metalness: 0.05 }),
      right: new THREE.MeshStandardMaterial({ color: base.clone().lerp(new THREE.Color(0x60a0f0), 0.35), roughness: 0.55, metalness: 0.05 }),
      accent: new THREE.MeshStandardMaterial({ color: 0x8f9bab, roughness: 0.5 }),
    };
    const side = (name: string) => (name.startsWith("Left") ? materials.left : name.startsWith("Right") ? materials.right : materials.centre);

    const bones = def.joints.map((j) => {
      const bone = new THREE.Bone();
      bone.name = j.name;
      bone.position.set(...j.offset);
      return bone;
    });
    def.joints.forEach((j, i) => {
      const bone = bones[i] as THREE.Bone;
      if (j.parent >= 0) (bones[j.parent] as THREE.Bone).add(bone);
      else this.object.add(bone);
    });

    const origin = new THREE.Vector3();
    const v = (o: Vec3) => new THREE.Vector3(...o);
    def.joints.forEach((j, i) => {
      const bone = bones[i] as THREE.Bone;
      const material = side(j.name);
      for (const c of def.children[i] ?? []) {
        const child = def.joints[c];
        if (!child) continue;
        for (const style of partStyles(j.name, child.name)) {
          const mesh = capsule(origin, v(child.offset), style, material);
          if (mesh) bone.add(mesh);
        }
      }
      if (j.endSite && j.name !== "Head") {
        for (const style of partStyles(j.name, "")) {
          const mesh = capsule(origin, v(j.endSite), style, material);
          if (mesh) bone.add(mesh);
        }
      }
      if (j.name === "Head") {
        const top = v(j.endSite ?? [0, 19, 0]);
        const radius = Math.max(8, top.length() * 0.52);
        const head = new THREE.Mesh(new THREE.SphereGeometry(radius, 28, 20), materials.centre);
        head.scale.set(0.9, 1.05, 0.95);
        head.position.copy(top).multiplyScalar(0.5);
        head.castShadow = true;
        bone.add(head);
        // A nose, so the facing direction (+Z) is visible.
        const nose = new THREE.Mesh(new THREE.SphereGeometry(radius * 0.17, 12, 8), materials.accent);
        nose.position.copy(head.position).add(new THREE.Vector3(0, -radius * 0.1, radius * 0.93));
        bone.add(nose);
      }
    });

    this.bones = bones;
    this.skeleton = new THREE.Skeleton(bones);
    this.object.updateMatrixWorld(true);
  }

  /** Rest (T-) pose at the skeleton's rest root position. */
  restPose(): void {
    this.def.joints.forEach((j, i) => {
      const bone = this.bones[i] as THREE.Bone;
      bone.quaternion.identity();
      bone.position.set(...j.offset);
    });
    this.object.updateMatrixWorld(true);
  }

  /**
   * Pose the bones: `root` is the Hips world position (3 numbers), `quats` the local
   * rotations xyzw in skeleton joint order (4 per joint).
   */
  setPose(root: ArrayLike<number>, quats: ArrayLike<number>): void {
    const bones = this.bones;
    for (let i = 0; i < bones.length; i++) {
      const o = i * 4;
      (bones[i] as THREE.Bone).quaternion.set(quats[o] as number, quats[o + 1] as number, quats[o + 2] as number, quats[o + 3] as number);
    }
    bones[0]?.position.set(root[0] as number, root[1] as number, root[2] as number);
    this.object.updateMatrixWorld(true);
  }

  /**
   * World position (cm) of a joint, or null for an unknown name. `"<joint>:end"` is the
   * joint's end site (e.g. `"RightHandIndex3:end"`, the index fingertip), null where it has none.
   */
  jointWorldPosition(name: string): [number, number, number] | null {
    const tip = name.endsWith(":end");
    const i = this.def.index.get(tip ? name.slice(0, -4) : name);
    const bone = i === undefined ? undefined : this.bones[i];
    if (!bone || i === undefined) return null;
    if (tip) {
      const site = this.def.joints[i]?.endSite;
      if (!site) return null;
      bone.localToWorld(this.scratch.set(...site));
    } else {
      bone.getWorldPosition(this.scratch);
    }
    return [this.scratch.x, this.scratch.y, this.scratch.z];
  }

  /** The pose now, as `setPose` takes it (for a character that joins mid-pose). */
  currentPose(): { root: number[]; quats: number[] } {
    return { root: (this.bones[0] as THREE.Bone).position.toArray(), quats: this.bones.flatMap((b) => b.quaternion.toArray()) };
  }

  /** Root (Hips) world position, for the camera to follow. */
  rootWorldPosition(target: THREE.Vector3): THREE.Vector3 {
    return (this.bones[0] as THREE.Bone).getWorldPosition(target);
  }
}
