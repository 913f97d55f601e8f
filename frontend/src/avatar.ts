/**
 * A character: a rigged GLB (Mixamo, Unreal-mannequin or Quaternius-modular bone names) that
 * plays the canonical motion by joint name.
 *
 * The rest is the skin's bind pose (the inverse bind matrices), not the nodes' pose in the
 * file: the Quaternius characters are stored mid-idle but bound in a T-pose. Bones whose
 * canonical parent is another node's (Quaternius hangs the feet off the root for IK, the
 * legs off the body) are moved under that node, keeping their bind transform.
 *
 * The canonical skeleton's rest frames are world-aligned (T-pose), so its local rotations
 * compose into world rotations G_j. A GLB bone has its own bind frame B_b (any orientation,
 * any rest pose: T, A, ...). Per bone we compute a rest correction D_b, the world rotation
 * that turns the bone's bind directions (to its children) onto the canonical rest directions,
 * so T_b = D_b B_b is the bone's frame in the canonical T-pose. Playing then sets the bone's
 * world rotation to G_j T_b: the canonical rotation applied relative to that rest.
 */
import * as THREE from "three";
import type { SkeletonDef } from "./skeleton";

const FINGERS = ["Thumb", "Index", "Middle", "Ring", "Pinky"] as const;

/** Other rigs' bone names (as three's GLTFLoader leaves them: without '.', ':') -> canonical joint. */
const ALIASES: ReadonlyMap<string, string> = (() => {
  const m = new Map<string, string>();
  // Unreal mannequin (UE4 / Quaternius UAL): pelvis, spine_01..03, clavicle_l, index_01_l, ...
  Object.entries({ pelvis: "Hips", spine_01: "Spine", spine_02: "Spine1", spine_03: "Spine2", neck_01: "Neck", head: "Head" }).forEach(([k, v]) => m.set(k, v));
  // Quaternius modular characters: Abdomen, Torso, Chest, Shoulder.L, Wrist.L, ...
  Object.entries({ Abdomen: "Spine", Torso: "Spine1", Chest: "Spine2" }).forEach(([k, v]) => m.set(k, v));
  for (const [s, side] of [["l", "Left"], ["r", "Right"]] as const) {
    const S = s.toUpperCase();
    const limbs: [string, string, string][] = [
      ["clavicle", "Shoulder", "Shoulder"], ["upperarm", "UpperArm", "Arm"], ["lowerarm", "LowerArm", "ForeArm"], ["hand", "Wrist", "Hand"],
      ["thigh", "UpperLeg", "UpLeg"], ["calf", "LowerLeg", "Leg"], ["foot", "Foot", "Foot"], ["ball", "", "ToeBase"],
    ];
    for (const [unreal, modular, canon] of limbs) {
      m.set(`${unreal}_${s}`, `${side}${canon}`);
      if (modular) m.set(`${modular}${S}`, `${side}${canon}`);
    }
    for (const f of FINGERS) {
      for (const k of [1, 2, 3]) {
        m.set(`${f.toLowerCase()}_0${k}_${s}`, `${side}Hand${f}${k}`);
        // Modular fingers start with a metacarpal (Index1.L): the knuckle is Index2.L. Thumbs have none.
        m.set(`${f}${f === "Thumb" ? k : k + 1}${S}`, `${side}Hand${f}${k}`);
      }
    }
  }
  return m;
})();

/**
 * The canonical joint a GLB node name stands for, or null. Mixamo names bones
 * `mixamorig:Hips`; three's GLTFLoader sanitises node names (drops ':' and '.'), so the
 * same bone also arrives as `mixamorigHips`. Plain `Hips` and `mixamorig1:`-style prefixes too,
 * and the Unreal-mannequin (`upperarm_l`) and Quaternius-modular (`UpperArm.L`) names.
 */
export function canonicalBoneName(name: string, canonical: ReadonlySet<string> | ReadonlyMap<string, unknown>): string | null {
  const bare = name.replace(/^mixamorig\d*[:_]?/i, "");
  if (canonical.has(bare)) return bare;
  const alias = ALIASES.get(bare.replace(/[.:]/g, ""));
  return alias !== undefined && canonical.has(alias) ? alias : null;
}

/** Put every skinned mesh's bones in the pose the mesh was bound in (bone world = inverse bind matrix). */
export function restoreBindPose(model: THREE.Object3D): void {
  model.updateMatrixWorld(true);
  const bind = new Map<THREE.Object3D, THREE.Matrix4>();
  model.traverse((o) => {
    const mesh = o as THREE.SkinnedMesh;
    if (!mesh.isSkinnedMesh) return;
    mesh.skeleton.bones.forEach((b, i) => {
      const inv = mesh.skeleton.boneInverses[i];
      // three skins with bindMatrixInverse · boneWorld · boneInverse · bindMatrix: the identity when boneWorld = boneInverse⁻¹.
      if (inv && !bind.has(b)) bind.set(b, inv.clone().invert());
    });
  });
  const local = new THREE.Matrix4();
  // Pre-order: a parent is posed (and its world matrix updated) before its children.
  model.traverse((o) => {
    const world = bind.get(o);
    if (!world) return;
    local.copy(o.parent ? o.parent.matrixWorld : new THREE.Matrix4()).invert().multiply(world);
    local.decompose(o.position, o.quaternion, o.scale);
    o.updateMatrixWorld(true);
  });
}

/** Move each mapped bone under its canonical parent's bone when it hangs elsewhere (keeping its world transform). */
function reparentToCanonical(map: BoneMap, skeleton: SkeletonDef): void {
  for (const j of skeleton.joints) {
    const node = map.byJoint.get(j.name);
    const parent = map.byJoint.get(skeleton.joints[j.parent]?.name ?? "");
    if (!node || !parent) continue;
    let above = node.parent;
    while (above && above !== parent) above = above.parent;
    if (!above) parent.attach(node);
  }
}

export interface BoneMap {
  /** Canonical joint name -> the node that plays it. */
  readonly byJoint: ReadonlyMap<string, THREE.Object3D>;
  /** Canonical joints the GLB has no bone for (they are simply not shown). */
  readonly missing: readonly string[];
}

/** Map a model's nodes onto the canonical joints by name (the first node of each name wins). */
export function mapBones(root: THREE.Object3D, skeleton: SkeletonDef): BoneMap {
  const byJoint = new Map<string, THREE.Object3D>();
  root.traverse((node) => {
    const joint = canonicalBoneName(node.name, skeleton.index);
    if (joint && !byJoint.has(joint)) byJoint.set(joint, node);
  });
  return { byJoint, missing: skeleton.joints.map((j) => j.name).filter((n) => !byJoint.has(n)) };
}

/**
 * The rotation that takes direction a1 onto b1 and the plane (a1, a2) onto (b1, b2); with a
 * missing or collinear second pair, the shortest rotation of a1 onto b1.
 */
export function alignRotation(a1: THREE.Vector3, b1: THREE.Vector3, a2?: THREE.Vector3, b2?: THREE.Vector3): THREE.Quaternion {
  const frame = (u: THREE.Vector3, v: THREE.Vector3): THREE.Matrix4 | null => {
    const e1 = u.clone().normalize();
    const e3 = new THREE.Vector3().crossVectors(u, v);
    if (e3.lengthSq() < 1e-8 * u.lengthSq() * v.lengthSq()) return null;
    e3.normalize();
    const e2 = new THREE.Vector3().crossVectors(e3, e1);
    return new THREE.Matrix4().makeBasis(e1, e2, e3);
  };
  const fa = a2 && frame(a1, a2);
  const fb = b2 && frame(b1, b2);
  if (fa && fb) return new THREE.Quaternion().setFromRotationMatrix(fb.multiply(fa.transpose()));
  return new THREE.Quaternion().setFromUnitVectors(a1.clone().normalize(), b1.clone().normalize());
}

/** The children whose directions define a joint's rest frame: the main one first. */
function frameChildren(skeleton: SkeletonDef, j: number): number[] {
  const kids = [...(skeleton.children[j] ?? [])];
  const name = (i: number) => skeleton.joints[i]?.name ?? "";
  const main = kids.find((k) => /HandMiddle1$/.test(name(k))) ?? kids[0];
  return main === undefined ? [] : [main, ...kids.filter((k) => k !== main)];
}

/**
 * Two children whose difference is the joint's sideways axis: left minus right (hips: the
 * thighs, chest: the clavicles), index minus pinky (hands). Rigs place such side branches
 * very differently (Unreal's clavicles sit 8 cm in front of the spine), so the plane of the
 * main child and one side branch can turn the frame a quarter turn; the axis between a
 * pair does not.
 */
function lateralPair(skeleton: SkeletonDef, j: number): [number, number] | null {
  const kids = skeleton.children[j] ?? [];
  const find = (re: RegExp) => kids.find((k) => re.test(skeleton.joints[k]?.name ?? ""));
  const left = find(/^Left(UpLeg|Shoulder)$/), right = find(/^Right(UpLeg|Shoulder)$/);
  if (left !== undefined && right !== undefined) return [left, right];
  const index = find(/HandIndex1$/), pinky = find(/HandPinky1$/);
  return index !== undefined && pinky !== undefined ? [index, pinky] : null;
}

interface Node {
  readonly node: THREE.Object3D;
  /** Index in `nodes` of the parent, -1 for the top bone. */
  readonly parent: number;
  /** Canonical joint index, or -1 for a bone that just follows its parent. */
  readonly joint: number;
  readonly bindLocal: THREE.Quaternion;
  /** T_b: the bone's world frame in the canonical T-pose (mapped bones only). */
  readonly rest: THREE.Quaternion;
}

const tmpQ = new THREE.Quaternion();
const tmpV = new THREE.Vector3();

export class Avatar {
  /** Add this to the scene; it is scaled so the avatar's hips stand as high as the mannequin's. */
  readonly object = new THREE.Group();
  readonly map: BoneMap;
  private readonly nodes: Node[] = [];
  private readonly topParentWorld = new THREE.Quaternion();
  private readonly world: THREE.Quaternion[];
  private readonly canonicalWorld: THREE.Quaternion[];
  private readonly hips: THREE.Object3D;
  private readonly hipsRest: THREE.Vector3;
  private readonly scale: number;

  /** `model` is the GLB's scene; `offsetX` (cm) puts it beside the mannequin. */
  constructor(
    model: THREE.Object3D,
    private readonly skeleton: SkeletonDef,
    offsetX = 0,
  ) {
    this.object.name = "avatar";
    this.object.add(model);
    restoreBindPose(model);
    this.object.updateMatrixWorld(true);
    this.map = mapBones(model, skeleton);
    const hips = this.map.byJoint.get(skeleton.joints[0]?.name ?? "Hips");
    if (!hips) throw new Error("the model has no hips bone (Mixamo, Unreal-mannequin or Quaternius names expected, e.g. mixamorig:Hips, pelvis)");
    this.hips = hips;
    if (this.map.byJoint.size < 10) throw new Error(`only ${this.map.byJoint.size} of the model's bones have known names`);
    reparentToCanonical(this.map, skeleton);
    this.object.updateMatrixWorld(true);

    // Everything below in the avatar's own space (this.object at identity).
    const inv = new THREE.Matrix4().copy(this.object.matrixWorld).invert();
    const posOf = (o: THREE.Object3D) => new THREE.Vector3().setFromMatrixPosition(o.matrixWorld).applyMatrix4(inv);
    const quatOf = (o: THREE.Object3D) => o.getWorldQuaternion(new THREE.Quaternion());

    // Scale: hips bind height against the canonical rest height (feet on the floor in both).
    const restHips = skeleton.joints[0]?.offset[1] ?? 95;
    const hipsPos = posOf(hips);
    this.scale = hipsPos.y > 1e-6 ? restHips / hipsPos.y : 1;
    this.hipsRest = hipsPos;

    const jointOf = new Map<THREE.Object3D, number>();
    for (const [name, node] of this.map.byJoint) jointOf.set(node, skeleton.index.get(name) as number);
    if (hips.parent) hips.parent.getWorldQuaternion(this.topParentWorld);

    // Depth-first from the hips: parents before children.
    const walk = (node: THREE.Object3D, parent: number) => {
      const joint = jointOf.get(node) ?? -1;
      const rest = joint >= 0 ? this.restFrame(node, joint, posOf, quatOf) : new THREE.Quaternion();
      this.nodes.push({ node, parent, joint, bindLocal: node.quaternion.clone(), rest });
      const me = this.nodes.length - 1;
      for (const c of node.children) if ((c as THREE.Bone).isBone || jointOf.has(c)) walk(c, me);
    };
    walk(hips, -1);
    this.world = this.nodes.map(() => new THREE.Quaternion());
    this.canonicalWorld = skeleton.joints.map(() => new THREE.Quaternion());

    this.object.scale.setScalar(this.scale);
    this.object.position.x = offsetX;
    this.object.updateMatrixWorld(true);
  }

  /** Number of canonical joints this avatar plays. */
  get mappedJoints(): number {
    return this.map.byJoint.size;
  }

  /** T_b = D_b B_b for a mapped bone: its bind frame turned so its children lie where the canonical rest has them. */
  private restFrame(node: THREE.Object3D, joint: number, posOf: (o: THREE.Object3D) => THREE.Vector3, quatOf: (o: THREE.Object3D) => THREE.Quaternion): THREE.Quaternion {
    const bind = quatOf(node);
    const origin = posOf(node);
    const pairs: [THREE.Vector3, THREE.Vector3][] = [];
    const mapped = (c: number) => this.map.byJoint.get(this.skeleton.joints[c]?.name ?? "");
    for (const c of frameChildren(this.skeleton, joint)) {
      const child = mapped(c);
      const def = this.skeleton.joints[c];
      if (!child || !def) continue;
      const a = posOf(child).sub(origin);
      if (a.lengthSq() > 1e-12) pairs.push([a, new THREE.Vector3(...def.offset)]);
      if (pairs.length === 2) break;
    }
    const lateral = lateralPair(this.skeleton, joint);
    const [l0, l1] = lateral ?? [-1, -1];
    const [n0, n1, d0, d1] = [mapped(l0), mapped(l1), this.skeleton.joints[l0], this.skeleton.joints[l1]];
    if (pairs.length === 2 && n0 && n1 && d0 && d1) {
      pairs[1] = [posOf(n0).sub(posOf(n1)), new THREE.Vector3(...d0.offset).sub(new THREE.Vector3(...d1.offset))];
    }
    // A leaf joint (head, fingertip, toe): its end bone (Mixamo's HeadTop_End, ...) against the end site.
    const site = this.skeleton.joints[joint]?.endSite;
    if (pairs.length === 0 && site) {
      const end = node.children.find((c) => c.position.lengthSq() > 0);
      if (end) pairs.push([posOf(end).sub(origin), new THREE.Vector3(...site)]);
    }
    if (pairs.length === 0) {
      // Nothing to measure: keep the parent's correction (D_parent), i.e. T = D_p B.
      const parentJoint = this.skeleton.joints[joint]?.parent ?? -1;
      const parent = this.nodes.find((n) => n.joint === parentJoint);
      if (!parent) return bind;
      const parentBind = quatOf(parent.node);
      const dParent = parent.rest.clone().multiply(parentBind.invert());
      return dParent.multiply(bind);
    }
    const [p1, p2] = pairs;
    const d = alignRotation((p1 as [THREE.Vector3, THREE.Vector3])[0], (p1 as [THREE.Vector3, THREE.Vector3])[1], p2?.[0], p2?.[1]);
    return d.multiply(bind);
  }

  /** World position (cm) of the bone that plays a canonical joint, or null when the model has none. */
  jointWorldPosition(name: string): [number, number, number] | null {
    const node = this.map.byJoint.get(name);
    if (!node) return null;
    node.getWorldPosition(tmpV);
    return [tmpV.x, tmpV.y, tmpV.z];
  }

  /** Same interface as the mannequin: Hips world position (cm) and canonical local rotations (xyzw). */
  setPose(root: ArrayLike<number>, quats: ArrayLike<number>): void {
    const sk = this.skeleton;
    for (let j = 0; j < sk.joints.length; j++) {
      const o = j * 4;
      const g = (this.canonicalWorld[j] as THREE.Quaternion).set(quats[o] as number, quats[o + 1] as number, quats[o + 2] as number, quats[o + 3] as number);
      const p = sk.joints[j]?.parent ?? -1;
      if (p >= 0) g.premultiply(this.canonicalWorld[p] as THREE.Quaternion);
    }
    for (let i = 0; i < this.nodes.length; i++) {
      const n = this.nodes[i] as Node;
      const parentWorld = n.parent >= 0 ? (this.world[n.parent] as THREE.Quaternion) : this.topParentWorld;
      const w = this.world[i] as THREE.Quaternion;
      if (n.joint >= 0) w.copy(this.canonicalWorld[n.joint] as THREE.Quaternion).multiply(n.rest);
      else w.copy(parentWorld).multiply(n.bindLocal);
      n.node.quaternion.copy(tmpQ.copy(parentWorld).invert().multiply(w));
    }
    // Hips: the canonical root displacement from rest, in the avatar's (unscaled) space.
    const rest = sk.joints[0]?.offset ?? [0, 95, 0];
    tmpV.set(((root[0] as number) - rest[0]) / this.scale, ((root[1] as number) - rest[1]) / this.scale, ((root[2] as number) - rest[2]) / this.scale).add(this.hipsRest);
    this.object.updateMatrixWorld(true);
    this.hips.parent?.worldToLocal(this.object.localToWorld(tmpV));
    this.hips.position.copy(tmpV);
    this.object.updateMatrixWorld(true);
  }
}

/** Load a GLB file (three's GLTFLoader, loaded on first use) and wrap it as an Avatar. */
export async function loadAvatar(data: ArrayBuffer, skeleton: SkeletonDef, offsetX: number): Promise<Avatar> {
  const { GLTFLoader } = await import("three/examples/jsm/loaders/GLTFLoader.js");
  const gltf = await new GLTFLoader().parseAsync(data, "");
  gltf.scene.traverse((o) => {
    if ((o as THREE.Mesh).isMesh) {
      o.castShadow = true;
      // Skinned meshes move out of their bind bounds; culling them by those bounds would hide them.
      o.frustumCulled = false;
    }
  });
  return new Avatar(gltf.scene, skeleton, offsetX);
}
