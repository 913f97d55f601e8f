"""Bandai Namco Research Motion Dataset BVH (22 joints, bones along local X, no fingers)."""

from __future__ import annotations

import re
from pathlib import Path

from gesticulate.formats.bvh import Bvh, read_bvh
from gesticulate.importers.retarget import Retargeter, SourcePose, calibrate
from gesticulate.motion.hands import relaxed_hands
from gesticulate.motion.motion import Motion
from gesticulate.skeleton import canonical_skeleton

JOINT_MAP = {
    "Hips": "Hips",
    "Spine": "Spine",
    "Spine2": "Chest",
    "Neck": "Neck",
    "Head": "Head",
    "LeftShoulder": "Shoulder_L",
    "LeftArm": "UpperArm_L",
    "LeftForeArm": "LowerArm_L",
    "LeftHand": "Hand_L",
    "RightShoulder": "Shoulder_R",
    "RightArm": "UpperArm_R",
    "RightForeArm": "LowerArm_R",
    "RightHand": "Hand_R",
    "LeftUpLeg": "UpperLeg_L",
    "LeftLeg": "LowerLeg_L",
    "LeftFoot": "Foot_L",
    "LeftToeBase": "Toes_L",
    "RightUpLeg": "UpperLeg_R",
    "RightLeg": "LowerLeg_R",
    "RightFoot": "Foot_R",
    "RightToeBase": "Toes_R",
}

_NAME = re.compile(r"dataset-(?P<set>\d)_(?P<content>[a-z-]+)_(?P<style>[a-z-]+)_(?P<take>\d+)$")


def is_bandai(bvh: Bvh) -> bool:
    return {"joint_Root", "Chest", "UpperArm_L", "Toes_R"} <= set(bvh.skeleton.names)


def parse_take_name(stem: str) -> dict[str, str]:
    """``dataset-1_bow_happy_001`` -> content, style, take (empty dict if it differs)."""
    m = _NAME.match(stem)
    return m.groupdict() if m else {}


def source_pose(bvh: Bvh) -> SourcePose:
    pos, rot = bvh.global_transforms()
    return SourcePose(bvh.skeleton, bvh.fps, pos, rot)


def retargeter_for(bvh: Bvh) -> Retargeter:
    """Calibrate on the take's first frame (Bandai takes start in a calm standing pose),
    snapped to the rig's axis conventions so the reference pose's small errors vanish."""
    target = canonical_skeleton()
    return calibrate(
        target, bvh.skeleton, JOINT_MAP, source_pose(bvh), reference_frame=0,
        unmapped_local=relaxed_hands(target), snap_degrees=35.0, twist_from_body=True,
    )


def import_bandai(path: str | Path | None = None, bvh: Bvh | None = None, name: str = "") -> Motion:
    if bvh is None:
        if path is None:
            raise ValueError("give a path or a parsed Bvh")
        bvh = read_bvh(path)
    name = name or (Path(path).stem if path else bvh.skeleton.name)
    if not is_bandai(bvh):
        raise ValueError(f"{name} is not a Bandai BVH (joint names differ)")
    motion = retargeter_for(bvh)(source_pose(bvh), name=name)
    motion.meta.update({"source": "bandai", **parse_take_name(name)})
    return motion
