"""Blender as a real client of our exports (``make check-blender``; Debian's ``blender``, headless).

Needs Debian's ``blender`` and ``python3-numpy`` (its glTF importer imports numpy).

Writes a take (the Bandai fixture take of the frontend tests, or a synthetic one without the
data folder) as BVH and as canonical GLB, imports each in ``blender -b`` and reads back the
joint count, the frame count and the right wrist's world position at three frames; ours come
from Gesticulate's forward kinematics. Passes when the counts agree and the wrist is within
0.5 cm at every frame. Prints a table and writes build/blender/report.json. (Debian's Blender
3.4 runs on Python 3.11, where its own BVH importer's ``open(path, 'rU')`` fails: the script
drops the 'U' for it; and its glTF importer's ``np.bool``, gone from Debian's numpy, is put back.)
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from gesticulate.formats.bvh import write_bvh
from gesticulate.formats.gltf import take_glb
from gesticulate.motion.kinematics import forward_kinematics
from gesticulate.paths import BUILD_DIR

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.fixtures.write_frontend_fixture import fixture_motion

TOLERANCE_CM = 0.5
JOINT = "RightHand"

# Runs inside Blender: import one file, report bones, frames and JOINT's world position per frame asked.
_BLENDER = r"""
import bpy, json, sys
path, kind, joint, frames, out = sys.argv[sys.argv.index("--") + 1:]
frames = [int(f) for f in frames.split(",")]
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = 30
if kind == "bvh":
    # Blender 3.4's BVH importer opens files with mode 'rU', which Python 3.11 (Debian's) refuses.
    import builtins
    _open = builtins.open
    builtins.open = lambda file, mode="r", *a, **k: _open(file, mode.replace("U", ""), *a, **k)
    bpy.ops.import_anim.bvh(filepath=path, global_scale=1.0, frame_start=1, use_fps_scale=False,
                            update_scene_fps=True, update_scene_duration=True)
else:
    # Its glTF importer still uses np.bool, gone from the numpy Debian ships beside it.
    import numpy
    numpy.bool = bool
    bpy.ops.import_scene.gltf(filepath=path)
arm = next(o for o in scene.objects if o.type == "ARMATURE")
action = arm.animation_data.action
start, end = (int(round(x)) for x in action.frame_range)
pb = arm.pose.bones[joint]
got = {}
for f in frames:
    scene.frame_set(start + f)
    p = arm.matrix_world @ pb.head
    got[f] = [p.x, p.y, p.z]
json.dump({"bones": len(arm.data.bones), "frames": end - start + 1, "positions": got,
           "version": bpy.app.version_string}, open(out, "w"))
"""


def blender_read(blender: str, path: Path, kind: str, frames: list[int], out: Path) -> dict[str, object]:
    script = out.with_suffix(".py")
    script.write_text(_BLENDER)
    subprocess.run([blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", str(script), "--", str(path), kind, JOINT,
                    ",".join(map(str, frames)), str(out)], check=True, capture_output=True, timeout=300)
    result: dict[str, object] = json.loads(out.read_text())
    return result


def to_ours(p: list[float], kind: str) -> np.ndarray:
    """Blender's Z-up world to our Y-up, +Z-forward one, in cm (BVH imports in its own cm, glTF in metres)."""
    x, y, z = p
    scale = 1.0 if kind == "bvh" else 100.0
    return np.array([x, z, -y]) * scale


def main() -> int:
    blender = shutil.which("blender")
    if blender is None:
        print("blender is not installed (Debian: apt-get install blender)", file=sys.stderr)
        return 2
    out = BUILD_DIR / "blender"
    out.mkdir(parents=True, exist_ok=True)
    motion = fixture_motion()
    write_bvh(out / "take.bvh", motion)
    (out / "take.glb").write_bytes(take_glb(motion))
    frames = [0, motion.num_frames // 2, motion.num_frames - 1]
    pos, _ = forward_kinematics(motion.skeleton, motion.rotations, motion.root_positions)
    want = pos[:, motion.skeleton.index(JOINT)]
    report: dict[str, object] = {"frames": motion.num_frames, "joints": motion.skeleton.num_joints}
    ok = True
    print(f"{'file':5} {'bones':>5} {'frames':>6}  {JOINT} error at frames {frames} (cm)   seconds")
    for kind in ("bvh", "glb"):
        t0 = time.perf_counter()
        got = blender_read(blender, out / f"take.{kind}", kind, frames, out / f"{kind}.json")
        seconds = time.perf_counter() - t0
        positions: dict[str, list[float]] = got["positions"]  # type: ignore[assignment]
        errors = [float(np.linalg.norm(to_ours(positions[str(f)], kind) - want[f])) for f in frames]
        good = got["bones"] == motion.skeleton.num_joints and got["frames"] == motion.num_frames and max(errors) < TOLERANCE_CM
        ok &= good
        report[kind] = {**got, "errors_cm": errors, "seconds": seconds, "pass": good}
        print(f"{kind:5} {got['bones']:>5} {got['frames']:>6}  {' '.join(f'{e:.4f}' for e in errors):36} {seconds:6.1f}"
              f"   {'ok' if good else 'FAIL'} (Blender {got['version']})")
    (out / "report.json").write_text(json.dumps(report, indent=1))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
