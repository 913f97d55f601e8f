/**
 * The backend's GLB export (backend/gesticulate/formats/gltf.py) as other tools read it:
 * gltf-validator finds no errors, and three's GLTFLoader + AnimationMixer put the joints
 * where the app does: the canonical skeleton within 0.5 cm of the motion JSON's forward
 * kinematics (the mannequin), a character within 0.5 cm of the app's own retarget of that
 * character (avatar.ts) at the same frames. The GLBs are written by the repository's Python
 * (.venv, or GESTICULATE_PYTHON) from the BVH fixture of the Python suite.
 */
import { execFileSync } from "node:child_process";
import { existsSync, mkdtempSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import * as THREE from "three";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";
import { validateBytes } from "gltf-validator";
import { describe, expect, it } from "vitest";
import { Avatar } from "../src/avatar";
import { Mannequin } from "../src/mannequin";
import { parseMotionText } from "../src/motionJson";
import { canonicalSkeleton as sk } from "../src/skeleton";

const repo = resolve(dirname(fileURLToPath(import.meta.url)), "../..");
const bvhPath = process.env.GESTICULATE_BVH_FIXTURE ? resolve(process.env.GESTICULATE_BVH_FIXTURE) : resolve(repo, "build/fixtures/canonical.bvh");
const python = process.env.GESTICULATE_PYTHON ?? resolve(repo, ".venv/bin/python");
const CHARACTERS = ["mannequin-f", "woman-casual"];
const TOLERANCE_CM = 0.5;

const WRITE = `
import json, sys
from pathlib import Path
from gesticulate.formats.gltf import take_glb
from gesticulate.formats.motion_json import motion_to_json
from gesticulate.importers.detect import import_motion
motion = import_motion(sys.argv[1])
out = Path(sys.argv[2])
(out / "motion.json").write_text(json.dumps(motion_to_json(motion)))
for avatar in sys.argv[3:]:
    (out / f"{avatar}.glb").write_bytes(take_glb(motion, avatar))
`;

function exported(): string {
  if (!existsSync(bvhPath)) throw new Error(`BVH fixture missing: ${bvhPath} (see the Makefile's frontend-test target)`);
  if (!existsSync(python)) throw new Error(`no Python at ${python}: make the venv (make test) or set GESTICULATE_PYTHON`);
  const dir = mkdtempSync(join(tmpdir(), "gesticulate-glb-"));
  execFileSync(python, ["-c", WRITE, bvhPath, dir, "canonical", ...CHARACTERS], { stdio: ["ignore", "ignore", "inherit"] });
  return dir;
}

const asArrayBuffer = (b: Buffer): ArrayBuffer => b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength) as ArrayBuffer;

async function played(path: string) {
  const gltf = await new GLTFLoader().parseAsync(asArrayBuffer(readFileSync(path)), "");
  const clip = gltf.animations[0];
  if (!clip) throw new Error(`${path} has no animation`);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true; // so the last frame isn't wrapped back to the first
  return {
    clip,
    /** World position (model units) of the node named `name` at `time`. */
    at(time: number): (name: string) => THREE.Vector3 | null {
      action.reset().play();
      mixer.setTime(time);
      gltf.scene.updateMatrixWorld(true);
      return (name) => gltf.scene.getObjectByName(name)?.getWorldPosition(new THREE.Vector3()) ?? null;
    },
  };
}

describe("GLB export", () => {
  const dir = exported();
  const motion = parseMotionText(readFileSync(join(dir, "motion.json"), "utf8"), sk);
  const frames = [0, Math.floor(motion.numFrames / 3), Math.floor(motion.numFrames / 2), motion.numFrames - 1];
  const poseAt = (f: number) => ({ root: motion.root.subarray(f * 3, f * 3 + 3), quats: motion.rotations.subarray(f * sk.joints.length * 4, (f + 1) * sk.joints.length * 4) });

  it("passes gltf-validator without errors", async () => {
    for (const name of ["canonical", ...CHARACTERS]) {
      const report = await validateBytes(new Uint8Array(readFileSync(join(dir, `${name}.glb`))));
      const errors = report.issues.messages.filter((m) => m.severity === 0);
      expect(errors, name).toEqual([]);
    }
  });

  it("canonical skeleton: three.js puts every joint within 0.5 cm of the motion JSON's", async () => {
    const glb = await played(join(dir, "canonical.glb"));
    expect(glb.clip.tracks.length).toBe(sk.joints.length + 1); // a rotation per joint, the hips' translation
    const mannequin = new Mannequin(sk);
    let worst = 0;
    for (const f of frames) {
      const get = glb.at(f / motion.fps);
      const { root, quats } = poseAt(f);
      mannequin.setPose(root, quats);
      for (const j of sk.joints) {
        const p = get(j.name);
        const want = mannequin.jointWorldPosition(j.name) as [number, number, number];
        if (!p) throw new Error(`no node ${j.name}`);
        worst = Math.max(worst, Math.hypot(p.x * 100 - want[0], p.y * 100 - want[1], p.z * 100 - want[2]));
      }
    }
    console.info(`canonical GLB: worst joint ${worst.toFixed(4)} cm over ${frames.length} frames`);
    expect(worst).toBeLessThan(TOLERANCE_CM);
  });

  for (const id of CHARACTERS) {
    it(`${id}: three.js plays the exported bones where the app's retarget puts them (within 0.5 cm)`, async () => {
      const glb = await played(join(dir, `${id}.glb`));
      const source = readFileSync(resolve(repo, "frontend/public/avatars", `${id}.glb`));
      const avatar = new Avatar((await new GLTFLoader().parseAsync(asArrayBuffer(source), "")).scene, sk, 0);
      const scale = avatar.object.scale.x; // cm per model unit
      let worst = 0, moved = 0;
      const first = new THREE.Vector3();
      for (const f of frames) {
        const get = glb.at(f / motion.fps);
        const { root, quats } = poseAt(f);
        avatar.setPose(root, quats);
        for (const [joint, node] of avatar.map.byJoint) {
          const p = get(node.name);
          const want = avatar.jointWorldPosition(joint) as [number, number, number];
          if (!p) throw new Error(`no node ${node.name}`);
          worst = Math.max(worst, Math.hypot(p.x * scale - want[0], p.y * scale - want[1], p.z * scale - want[2]));
        }
        const hand = get(avatar.map.byJoint.get("RightHand")?.name ?? "") as THREE.Vector3;
        if (f === 0) first.copy(hand);
        moved = Math.max(moved, hand.distanceTo(first) * scale);
      }
      console.info(`${id} GLB: worst bone ${worst.toFixed(4)} cm over ${frames.length} frames, right hand travels ${moved.toFixed(1)} cm`);
      expect(moved).toBeGreaterThan(5); // the take really moves the hand
      expect(worst).toBeLessThan(TOLERANCE_CM);
    });
  }
});
