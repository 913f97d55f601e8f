/**
 * A Mixamo-style rigged GLB, written from the canonical skeleton for the avatar test: bones
 * named `mixamorig:<Joint>`, metres, arms in an A-pose, every bone's bind frame turned
 * differently (as exporters do), and a skinned mesh of one box per bone.
 */
import { readFileSync } from "node:fs";
import { resolve } from "node:path";
import * as THREE from "three";
import { repoRoot } from "../paths";

interface JointDoc {
  name: string;
  parent: string | null;
  offset: [number, number, number];
}

export function mixamoGlb(armDrop = 0.5): Buffer {
  const doc = JSON.parse(readFileSync(resolve(repoRoot, "shared/skeleton.json"), "utf8")) as { joints: JointDoc[] };
  const joints = doc.joints;
  const index = new Map(joints.map((j, i) => [j.name, i]));
  const parentOf = (j: JointDoc) => (j.parent === null ? -1 : (index.get(j.parent) as number));

  // Bind pose in world space (metres): canonical rest, then each arm turned down about its shoulder joint.
  const world: THREE.Vector3[] = [];
  joints.forEach((j, i) => {
    const p = parentOf(j);
    world[i] = new THREE.Vector3(...j.offset).multiplyScalar(0.01).add(p >= 0 ? (world[p] as THREE.Vector3) : new THREE.Vector3());
  });
  for (const side of ["Left", "Right"]) {
    const pivot = (world[index.get(`${side}Arm`) as number] as THREE.Vector3).clone();
    const turn = new THREE.Quaternion().setFromAxisAngle(new THREE.Vector3(0, 0, 1), side === "Left" ? -armDrop : armDrop);
    joints.forEach((j, i) => {
      if (j.name.startsWith(`${side}ForeArm`) || j.name.startsWith(`${side}Hand`)) (world[i] as THREE.Vector3).sub(pivot).applyQuaternion(turn).add(pivot);
    });
  }
  const bindRot = joints.map((_, i) => new THREE.Quaternion().setFromEuler(new THREE.Euler(0.5 * i, 0.9 - 0.3 * i, 0.15 * i * i)));

  // Nodes: 0 = Armature, 1..n = bones, n+1 = the skinned mesh.
  const nodes: Record<string, unknown>[] = [{ name: "Armature", children: [1] }];
  joints.forEach((j, i) => {
    const p = parentOf(j);
    const pq = p >= 0 ? (bindRot[p] as THREE.Quaternion).clone().invert() : new THREE.Quaternion();
    const t = (world[i] as THREE.Vector3).clone().sub(p >= 0 ? (world[p] as THREE.Vector3) : new THREE.Vector3()).applyQuaternion(pq);
    const r = pq.clone().multiply(bindRot[i] as THREE.Quaternion);
    const children = joints.flatMap((c, k) => (parentOf(c) === i ? [k + 1] : []));
    nodes.push({ name: `mixamorig:${j.name}`, translation: t.toArray(), rotation: r.toArray(), ...(children.length ? { children } : {}) });
  });
  const meshNode = nodes.length;
  nodes.push({ name: "Body", mesh: 0, skin: 0 });

  // One box per bone, from the joint to its first child (a cube at a leaf), weighted to it alone.
  const pos: number[] = [], jnt: number[] = [], wgt: number[] = [], idx: number[] = [];
  joints.forEach((j, i) => {
    const a = world[i] as THREE.Vector3;
    const child = joints.findIndex((c) => parentOf(c) === i);
    const b = child >= 0 ? (world[child] as THREE.Vector3) : a.clone().add(new THREE.Vector3(0, 0.02, 0));
    const dir = b.clone().sub(a);
    const h = /Hand(Thumb|Index|Middle|Ring|Pinky)/.test(j.name) ? 0.006 : /Spine|Hips/.test(j.name) ? 0.07 : 0.03;
    const u = new THREE.Vector3().crossVectors(dir, Math.abs(dir.y) > 0.9 * dir.length() ? new THREE.Vector3(1, 0, 0) : new THREE.Vector3(0, 1, 0)).setLength(h);
    const v = new THREE.Vector3().crossVectors(dir, u).setLength(h);
    const base = pos.length / 3;
    for (let k = 0; k < 8; k++) {
      const p = (k & 4 ? b : a).clone().addScaledVector(u, k & 1 ? 1 : -1).addScaledVector(v, k & 2 ? 1 : -1);
      pos.push(p.x, p.y, p.z);
      jnt.push(i, 0, 0, 0);
      wgt.push(1, 0, 0, 0);
    }
    for (const [a, b, cc, d] of [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]] as const) {
      idx.push(base + a, base + b, base + cc, base + a, base + cc, base + d);
    }
  });
  const ibm: number[] = [];
  joints.forEach((_, i) => {
    const m = new THREE.Matrix4().compose(world[i] as THREE.Vector3, bindRot[i] as THREE.Quaternion, new THREE.Vector3(1, 1, 1)).invert();
    ibm.push(...m.elements);
  });

  const parts = [new Float32Array(pos), new Uint16Array(jnt), new Float32Array(wgt), new Uint16Array(idx), new Float32Array(ibm)];
  const views: Record<string, unknown>[] = [];
  let offset = 0;
  for (const a of parts) {
    views.push({ buffer: 0, byteOffset: offset, byteLength: a.byteLength });
    offset += Math.ceil(a.byteLength / 4) * 4;
  }
  const bin = Buffer.alloc(offset);
  let at = 0;
  for (const a of parts) {
    Buffer.from(a.buffer, a.byteOffset, a.byteLength).copy(bin, at);
    at += Math.ceil(a.byteLength / 4) * 4;
  }
  const min = [0, 1, 2].map((k) => Math.min(...pos.filter((_, i) => i % 3 === k)));
  const max = [0, 1, 2].map((k) => Math.max(...pos.filter((_, i) => i % 3 === k)));
  const n = pos.length / 3;
  const gltf = {
    asset: { version: "2.0", generator: "gesticulate e2e" },
    scene: 0,
    scenes: [{ nodes: [0, meshNode] }],
    nodes,
    skins: [{ joints: joints.map((_, i) => i + 1), inverseBindMatrices: 4, skeleton: 1 }],
    meshes: [{ primitives: [{ attributes: { POSITION: 0, JOINTS_0: 1, WEIGHTS_0: 2 }, indices: 3 }] }],
    accessors: [
      { bufferView: 0, componentType: 5126, count: n, type: "VEC3", min, max },
      { bufferView: 1, componentType: 5123, count: n, type: "VEC4" },
      { bufferView: 2, componentType: 5126, count: n, type: "VEC4" },
      { bufferView: 3, componentType: 5123, count: idx.length, type: "SCALAR" },
      { bufferView: 4, componentType: 5126, count: joints.length, type: "MAT4" },
    ],
    bufferViews: views,
    buffers: [{ byteLength: bin.length }],
  };
  let json = Buffer.from(JSON.stringify(gltf), "utf8");
  json = Buffer.concat([json, Buffer.alloc((4 - (json.length % 4)) % 4, 0x20)]);
  const header = Buffer.alloc(12);
  header.writeUInt32LE(0x46546c67, 0);
  header.writeUInt32LE(2, 4);
  header.writeUInt32LE(12 + 8 + json.length + 8 + bin.length, 8);
  const chunk = (type: number, data: Buffer) => {
    const head = Buffer.alloc(8);
    head.writeUInt32LE(data.length, 0);
    head.writeUInt32LE(type, 4);
    return Buffer.concat([head, data]);
  };
  return Buffer.concat([header, chunk(0x4e4f534a, json), chunk(0x004e4942, bin)]);
}
