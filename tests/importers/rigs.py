"""Small BVH files in the layouts of rigs whose real files are not available here.

Each rig is laid out from the canonical rest pose (inserted joints sit on the bone they
split), so a canonical motion re-expressed on it must come back unchanged on import.
"""

from __future__ import annotations

import numpy as np

from gesticulate.formats.bvh import format_bvh
from gesticulate.motion.kinematics import global_rotations, local_from_global
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import quat_conjugate, quat_multiply, quat_rotate
from gesticulate.skeleton import Skeleton

FINGERS = {"Thumb": "T", "Index": "I", "Middle": "M", "Ring": "R", "Pinky": "P"}


def _beat_layout(canon: Skeleton) -> list[tuple[str, str | None, np.ndarray, str | None]]:
    """(name, parent, rest position, canonical joint it copies or None) in BEAT's layout."""
    rest = canon.rest_positions()

    def at(n: str) -> np.ndarray:
        return rest[canon.index(n)]

    def tip(n: str) -> np.ndarray:
        return at(n) + canon.end_sites[canon.index(n)]

    rows = [("Hips", None, at("Hips"), "Hips"), ("Spine", "Hips", at("Spine"), "Spine"),
            ("Spine1", "Spine", at("Spine1"), "Spine1"),
            ("Spine2", "Spine1", (at("Spine1") + at("Spine2")) / 2, None), ("Spine3", "Spine2", at("Spine2"), "Spine2"),
            ("Neck", "Spine3", at("Neck"), "Neck"), ("Neck1", "Neck", (at("Neck") + at("Head")) / 2, None),
            ("Head", "Neck1", at("Head"), "Head"), ("HeadEnd", "Head", tip("Head"), None)]
    for side, s in (("Right", "R"), ("Left", "L")):
        rows += [(f"{s}Shoulder", "Spine3", at(f"{side}Shoulder"), f"{side}Shoulder"),
                 (f"{s}Arm", f"{s}Shoulder", at(f"{side}Arm"), f"{side}Arm"),
                 (f"{s}Arm1", f"{s}Arm", at(f"{side}ForeArm"), f"{side}ForeArm"),
                 (f"{s}Hand", f"{s}Arm1", at(f"{side}Hand"), f"{side}Hand")]
        for finger in ("Middle", "Ring", "Pinky", "Index", "Thumb"):
            letter = FINGERS[finger]
            parent = f"{s}Hand"
            if finger in ("Ring", "Pinky", "Index"):
                meta = f"{s}Hand{letter}"
                rows.append((meta, parent, 0.6 * at(f"{side}Hand") + 0.4 * at(f"{side}Hand{finger}1"), None))
                parent = meta
            for k in (1, 2, 3):
                name = f"{s}Hand{letter}{k}"
                rows.append((name, parent, at(f"{side}Hand{finger}{k}"), f"{side}Hand{finger}{k}"))
                parent = name
            rows.append((f"{s}Hand{letter}4", parent, tip(f"{side}Hand{finger}3"), None))
    for side, s in (("Right", "R"), ("Left", "L")):
        rows += [(f"{s}UpLeg", "Hips", at(f"{side}UpLeg"), f"{side}UpLeg"),
                 (f"{s}Leg", f"{s}UpLeg", at(f"{side}Leg"), f"{side}Leg"),
                 (f"{s}Foot", f"{s}Leg", at(f"{side}Foot"), f"{side}Foot"),
                 (f"{s}FootF", f"{s}Foot", (at(f"{side}Foot") + at(f"{side}ToeBase")) / 2, None),
                 (f"{s}ToeBase", f"{s}FootF", at(f"{side}ToeBase"), f"{side}ToeBase"),
                 (f"{s}ToeBaseEnd", f"{s}ToeBase", tip(f"{side}ToeBase"), None)]
    return rows


def _mocca_layout(canon: Skeleton) -> list[tuple[str, str | None, np.ndarray, str | None]]:
    """51 joints with Mixamo names: the canonical skeleton without Spine2."""
    rest = canon.rest_positions()
    rows = []
    for j, name in enumerate(canon.names):
        if name == "Spine2":
            continue
        p = canon.parents[j]
        parent = None if p < 0 else canon.names[p]
        rows.append((name, "Spine1" if parent == "Spine2" else parent, rest[j], name))
    return rows


def _skeleton(rows, name: str, to_world: np.ndarray, scale: float) -> Skeleton:
    names = tuple(r[0] for r in rows)
    parents = tuple(-1 if r[1] is None else names.index(r[1]) for r in rows)
    pos = np.array([quat_rotate(to_world, r[2]) * scale for r in rows])
    offsets = np.array([pos[j] - (pos[p] if p >= 0 else 0.0) for j, p in enumerate(parents)])
    return Skeleton(names, parents, offsets, {}, name=name)


def write_rig_bvh(motion: Motion, rig: str, fps: float, z_up: bool = False, scale: float = 1.0) -> str:
    """The canonical ``motion`` (at its own fps, relabelled ``fps``) as BVH text of ``rig``."""
    canon = motion.skeleton
    rows = _beat_layout(canon) if rig == "beat" else _mocca_layout(canon)
    # Z up: the world turned by +90 degrees about X, (x, y, z) -> (x, -z, y).
    to_world = np.array([np.sin(np.pi / 4), 0.0, 0.0, np.cos(np.pi / 4)]) if z_up else np.array([0.0, 0.0, 0.0, 1.0])
    sk = _skeleton(rows, rig, to_world, scale)
    g_canon = global_rotations(canon, motion.rotations)
    t = motion.num_frames
    glob = np.empty((t, sk.num_joints, 4))
    for j, (_, _, _, copy) in enumerate(rows):
        g = g_canon[:, canon.index(copy)] if copy is not None else glob[:, sk.parents[j]]
        # A rotation seen from the turned world: W g W^-1.
        glob[:, j] = quat_multiply(quat_multiply(to_world, g), quat_conjugate(to_world))
    local = local_from_global(sk, glob)
    root = quat_rotate(to_world, motion.root_positions) * scale
    return format_bvh(Motion(sk, fps, root, local))
