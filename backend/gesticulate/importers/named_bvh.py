"""BVH rigs recognised by joint names: BEAT (75 joints), MOCCA / Semantic Gesticulator
(51 joints, 60 fps), Mixamo and the canonical skeleton itself.

These rigs rest in a T-pose with world-aligned joint frames, so the rest-pose correction
is the swing between the two rigs' rest bone directions. Z-up rigs and rigs that face
another way are turned to Y up, +Z forward first; every take is resampled to 30 fps (by the retargeter).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from gesticulate.formats.bvh import Bvh, read_bvh
from gesticulate.importers.retarget import SourcePose, calibrate, snap_to_axes
from gesticulate.motion.hands import relaxed_hands
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import matrix_to_quat, quat_identity, quat_multiply, quat_rotate
from gesticulate.skeleton import Skeleton, canonical_skeleton

_FINGER_LETTER = {"Thumb": "T", "Index": "I", "Middle": "M", "Ring": "R", "Pinky": "P"}


def _beat_map() -> dict[str, str]:
    m = {"Hips": "Hips", "Spine": "Spine", "Spine1": "Spine1", "Spine2": "Spine3", "Neck": "Neck", "Head": "Head"}
    for side, s in (("Left", "L"), ("Right", "R")):
        m |= {f"{side}Shoulder": f"{s}Shoulder", f"{side}Arm": f"{s}Arm", f"{side}ForeArm": f"{s}Arm1",
              f"{side}Hand": f"{s}Hand", f"{side}UpLeg": f"{s}UpLeg", f"{side}Leg": f"{s}Leg",
              f"{side}Foot": f"{s}Foot", f"{side}ToeBase": f"{s}ToeBase"}
        for finger, letter in _FINGER_LETTER.items():
            for k in (1, 2, 3):
                m[f"{side}Hand{finger}{k}"] = f"{s}Hand{letter}{k}"
    return m


def _mixamo_map(skeleton: Skeleton) -> dict[str, str]:
    """Canonical name -> source name for Mixamo-style names (any ``prefix:``)."""
    by_bare = {re.sub(r"^.*:", "", n): n for n in skeleton.names}
    target = canonical_skeleton()
    return {t: by_bare[t] for t in target.names if t in by_bare}


RIG_MAPS = {"beat": _beat_map}
REQUIRED = ("Hips", "Spine", "Neck", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm",
            "RightForeArm", "RightHand", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot")


def detect_rig(bvh: Bvh) -> tuple[str, dict[str, str]]:
    """The rig's name and its canonical -> source joint map; ValueError if unknown."""
    names = set(bvh.skeleton.names)
    if {"RHandM1", "LArm1", "Spine3", "RFootF"} <= names:
        return "beat", _beat_map()
    mapping = _mixamo_map(bvh.skeleton)
    missing = [n for n in REQUIRED if n not in mapping]
    if missing:
        raise ValueError(
            "unknown BVH rig: could not find joints " + ", ".join(missing)
            + " (known rigs: canonical/Mixamo names, BEAT 75-joint, MOCCA 51-joint, Bandai)"
        )
    count = bvh.skeleton.num_joints
    rig = "canonical" if count == canonical_skeleton().num_joints and set(mapping.values()) == names else (
        "mocca" if count == 51 else "mixamo")
    return rig, mapping


def _world_alignment(skeleton: Skeleton, mapping: dict[str, str]) -> np.ndarray:
    """Rotation turning the rig's rest pose to Y up, character's left +X, facing +Z."""
    rest = skeleton.rest_positions()

    def at(name: str) -> np.ndarray:
        return rest[skeleton.index(mapping[name])]

    up = at("Head") - at("Hips")
    left = at("LeftArm") - at("RightArm")
    up /= np.linalg.norm(up)
    left = left - up * np.dot(left, up)
    left /= np.linalg.norm(left)
    forward = np.cross(left, up)
    source_axes = np.stack([left, up, forward], axis=0)  # rows: where +X, +Y, +Z are
    # Rigs are authored along the axes; a slightly leaning rest pose must not tilt the world.
    return snap_to_axes(matrix_to_quat(source_axes), 45.0)


def source_pose(bvh: Bvh, alignment: np.ndarray) -> SourcePose:
    pos, rot = bvh.global_transforms()
    return SourcePose(bvh.skeleton, bvh.fps, quat_rotate(alignment, pos), quat_multiply(alignment, rot))


def import_named_bvh(path: str | Path | None = None, bvh: Bvh | None = None) -> Motion:
    """Import a BVH of a rig known by its joint names onto the canonical skeleton (30 fps)."""
    if bvh is None:
        if path is None:
            raise ValueError("give a path or a parsed Bvh")
        bvh = read_bvh(path)
    rig, mapping = detect_rig(bvh)
    align = _world_alignment(bvh.skeleton, mapping)
    target = canonical_skeleton()
    n = bvh.skeleton.num_joints
    rest = SourcePose(bvh.skeleton, bvh.fps, quat_rotate(align, bvh.skeleton.rest_positions())[None],
                      np.tile(align, (1, n, 1)))
    has_fingers = any(t.endswith("Index1") for t in mapping)
    fill = quat_identity((target.num_joints,)) if has_fingers else relaxed_hands(target)
    rt = calibrate(target, bvh.skeleton, mapping, rest, unmapped_local=fill, twist_from_body=False)
    motion = rt(source_pose(bvh, align), name=Path(path).stem if path else bvh.skeleton.name)
    motion.meta.update({"source": rig})
    return motion

