/**
 * Fidelity of the bundled characters: each one plays a real take (the BVH fixture the Python
 * suite writes) and a synthetic motion that bends every joint, fingers included; per bone
 * (joint to child, both mapped), the direction on the character against the canonical
 * skeleton's, mean cosine over bones and frames >= 0.99.
 */
import { existsSync, readFileSync } from "node:fs";
import { dirname, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import * as THREE from "three";
import { BVHLoader } from "three/examples/jsm/loaders/BVHLoader.js";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";
import { describe, expect, it } from "vitest";
import { Avatar } from "../src/avatar";
import { BUNDLED_CHARACTERS } from "../src/characters";
import { Mannequin } from "../src/mannequin";
import { canonicalSkeleton as sk } from "../src/skeleton";
import { axisAngle } from "./helpers";

const frontendDir = resolve(dirname(fileURLToPath(import.meta.url)), "..");
const bvhPath = process.env.GESTICULATE_BVH_FIXTURE ? resolve(process.env.GESTICULATE_BVH_FIXTURE) : resolve(frontendDir, "../build/fixtures/canonical.bvh");

async function loadBundled(id: string): Promise<Avatar> {
  const buf = readFileSync(resolve(frontendDir, "public/avatars", `${id}.glb`));
  const gltf = await new GLTFLoader().parseAsync(buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength) as ArrayBuffer, "");
  return new Avatar(gltf.scene, sk, 0);
}

type Pose = { root: number[]; quats: number[] };

/** The fixture take's frames as canonical poses (every 3rd frame). */
function takePoses(): Pose[] {
  if (!existsSync(bvhPath)) throw new Error(`BVH fixture missing: ${bvhPath} (see the Makefile's frontend-test target)`);
  const { skeleton, clip } = new BVHLoader().parse(readFileSync(bvhPath, "utf8"));
  const root = skeleton.bones[0] as THREE.Bone;
  const byName = new Map(skeleton.bones.map((b) => [b.name, b]));
  const mixer = new THREE.AnimationMixer(root);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  const times = clip.tracks[0]?.times ?? new Float32Array();
  const poses: Pose[] = [];
  for (let f = 0; f < times.length; f += 3) {
    action.reset().play();
    mixer.setTime(times[f] as number);
    root.updateMatrixWorld(true);
    poses.push({
      root: root.position.toArray(),
      quats: sk.joints.flatMap((j) => (byName.get(j.name) as THREE.Bone).quaternion.toArray()),
    });
  }
  return poses;
}

/** Every joint bent about a different axis, fingers curling, the whole range over 60 frames. */
function syntheticPoses(): Pose[] {
  return Array.from({ length: 60 }, (_, t) => ({
    root: [3 * Math.sin(t / 9), 95 + 2 * Math.sin(t / 5), 0],
    quats: sk.joints.flatMap((j, i) => {
      const finger = /Hand(Index|Middle|Ring|Pinky|Thumb)\d$/.test(j.name);
      const axis = finger ? ([0, 0, j.name.startsWith("Left") ? -1 : 1] as [number, number, number]) : (new THREE.Vector3(Math.sin(i), Math.cos(2 * i), Math.sin(3 * i + 1)).normalize().toArray() as [number, number, number]);
      return axisAngle(axis, (finger ? 0.6 : 0.5) * (1 + Math.sin(t / 7 + i)));
    }),
  }));
}

/**
 * The segments compared: every joint to its main child (the only one, or Spine / Neck /
 * HandMiddle1 where it branches), and the sideways axes of the pelvis, the chest and the
 * palms (left minus right thigh and clavicle, index minus pinky). Left out, and reported
 * apart as `raw`: the branch offsets inside those rigid parts (pelvis to thigh, chest to
 * clavicle, palm to finger base), whose directions are the rig's proportions, not motion
 * (the mannequin's thighs start 3 cm above its pelvis joint, the canonical ones 6 cm below).
 */
function segments(avatar: Avatar): { limbs: [string, string][]; lateral: [string, string, string, string][]; branches: [string, string][] } {
  const name = (i: number) => sk.joints[i]?.name ?? "";
  const has = (n: string) => avatar.map.byJoint.has(n);
  const limbs: [string, string][] = [], branches: [string, string][] = [];
  for (const j of sk.joints) {
    const kids = (sk.children[j.index] ?? []).map(name).filter(has);
    if (!has(j.name) || !kids.length) continue;
    const main = kids.find((k) => /^(Spine|Neck|(Left|Right)HandMiddle1)$/.test(k)) ?? kids[0] as string;
    for (const k of kids) (k === main ? limbs : branches).push([j.name, k]);
  }
  const lateral: [string, string, string, string][] = [["RightUpLeg", "LeftUpLeg", "Hips", ""], ["RightShoulder", "LeftShoulder", "Spine2", ""]];
  for (const side of ["Left", "Right"]) lateral.push([`${side}HandPinky1`, `${side}HandIndex1`, `${side}Hand`, ""]);
  return { limbs, lateral: lateral.filter(([a, b]) => has(a) && has(b)), branches };
}

interface Fidelity { mean: number; worst: number; worstBone: string; segments: number; raw: number }

/** Mean and worst cosine between character and canonical segment directions over `poses`. */
function boneCosines(avatar: Avatar, poses: Pose[]): Fidelity {
  const mannequin = new Mannequin(sk);
  const { limbs, lateral, branches } = segments(avatar);
  const pairs: [string, string][] = [...limbs, ...lateral.map(([a, b]) => [a, b] as [string, string])];
  let sum = 0, n = 0, worst = 1, worstBone = "", rawSum = 0, rawN = 0;
  const dir = (get: (name: string) => [number, number, number] | null, a: string, b: string) => {
    const pa = get(a), pb = get(b);
    if (!pa || !pb) throw new Error(`no ${a} or ${b}`);
    return new THREE.Vector3(pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]).normalize();
  };
  const cos = (a: string, b: string) => dir((x) => avatar.jointWorldPosition(x), a, b).dot(dir((x) => mannequin.jointWorldPosition(x), a, b));
  for (const p of poses) {
    mannequin.setPose(p.root, p.quats);
    avatar.setPose(p.root, p.quats);
    for (const [a, b] of pairs) {
      const c = cos(a, b);
      sum += c;
      n++;
      if (c < worst) [worst, worstBone] = [c, `${a}->${b}`];
    }
    for (const [a, b] of [...limbs, ...branches]) {
      rawSum += cos(a, b);
      rawN++;
    }
  }
  return { mean: sum / n, worst, worstBone, segments: pairs.length, raw: rawSum / rawN };
}

describe("bundled characters", () => {
  const take = takePoses();
  const synthetic = syntheticPoses();
  for (const c of BUNDLED_CHARACTERS) {
    it(`${c.id}: bone directions follow the canonical skeleton (mean cosine >= 0.99), fingers included`, async () => {
      const avatar = await loadBundled(c.id);
      // Every joint but the toes (the modular rigs have none) has a bone, fingers included.
      const missing = avatar.map.missing.filter((m) => !/ToeBase$/.test(m));
      expect(missing).toEqual([]);
      for (const [what, poses] of [["take", take], ["synthetic", synthetic]] as const) {
        const r = boneCosines(avatar, poses);
        console.info(`${c.id} ${what}: ${r.segments} segments, ${poses.length} frames, mean cosine ${r.mean.toFixed(4)}, worst ${r.worst.toFixed(3)} (${r.worstBone}); every joint-child pair, branch offsets too: ${r.raw.toFixed(4)}`);
        expect(r.mean).toBeGreaterThanOrEqual(0.99);
      }
    });
  }
});
