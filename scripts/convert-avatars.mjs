#!/usr/bin/env node
/**
 * Bundle the CC0 Quaternius characters as compact .glb files in frontend/public/avatars/.
 *
 * Decision: the repository keeps the converted files (small, CC0) and this script, so the
 * conversion can be redone from ../shared/data/avatars. Per character: the animation clips
 * (the modular ones carry 24, most of their bytes) and props (Men_Suit's pistol) go; meshes
 * are welded and de-duplicated. Not quantised: that folds the dequantisation into the inverse
 * bind matrices, which the app reads as the bind pose (4.95 MiB in all this way, 3.85 quantised).
 * The rig is kept as it is: the app maps bones by name and reparents the modular characters'
 * IK feet at load, so a user's own GLB of the same rig plays the same.
 *
 *   node scripts/convert-avatars.mjs [SOURCE_DIR] [OUT_DIR]
 */
import { mkdirSync, statSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { NodeIO } from "@gltf-transform/core";
import { ALL_EXTENSIONS } from "@gltf-transform/extensions";
import { dedup, prune, weld } from "@gltf-transform/functions";

const repo = resolve(dirname(fileURLToPath(import.meta.url)), "..");
const source = resolve(process.argv[2] ?? join(repo, "..", "shared", "data", "avatars"));
const out = resolve(process.argv[3] ?? join(repo, "frontend", "public", "avatars"));

/** id (file name in the app) -> source file, and node names to drop (props, not the body). */
export const AVATARS = [
  { id: "mannequin-f", file: "quaternius-ual2/Mannequin_F.glb", drop: [] },
  { id: "man-hoodie", file: "quaternius-modular/Men_Casual_Hoodie.gltf", drop: [] },
  { id: "man-suit", file: "quaternius-modular/Men_Suit.gltf", drop: ["Pistol"] },
  { id: "woman-casual", file: "quaternius-modular/Women_Casual.gltf", drop: [] },
  { id: "woman-suit", file: "quaternius-modular/Women_Suit.gltf", drop: [] },
];

const io = new NodeIO().registerExtensions(ALL_EXTENSIONS);
mkdirSync(out, { recursive: true });
let total = 0;
for (const a of AVATARS) {
  const src = join(source, a.file);
  const doc = await io.read(src);
  const root = doc.getRoot();
  for (const anim of root.listAnimations()) anim.dispose();
  for (const node of root.listNodes()) if (a.drop.includes(node.getName())) node.dispose();
  await doc.transform(
    prune(),
    weld(),
    dedup(),
  );
  const dst = join(out, `${a.id}.glb`);
  await io.write(dst, doc);
  const size = statSync(dst).size;
  total += size;
  console.log(`${a.id}.glb  ${(size / 1024).toFixed(0)} KiB  (from ${(statSync(src).size / 1024).toFixed(0)} KiB ${a.file})`);
}
console.log(`total ${(total / 1024 / 1024).toFixed(2)} MiB`);
