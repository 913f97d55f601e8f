"""SMPL-X motion (BEAT2 ``.npz``): 55 joints of local axis-angle, world-aligned rest frames.

SMPL-X rest offsets depend on body shape and come with the (non-redistributable) body
model, so a reference skeleton is read from a BVH in SMPL-X layout instead
(``smplx_reference_*.bvh``: metres, Z up); shapes differ only a little between people.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from gesticulate.constants import FPS
from gesticulate.formats.bvh import read_bvh
from gesticulate.importers.retarget import Retargeter, SourcePose, calibrate
from gesticulate.motion.hands import relaxed_hands
from gesticulate.motion.kinematics import forward_kinematics
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import axis_angle_to_quat
from gesticulate.skeleton import Skeleton, canonical_skeleton

_BODY = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2",
    "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck",
    "left_collar", "right_collar", "head", "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist", "right_wrist", "jaw", "left_eye", "right_eye",
)
_FINGERS = ("index", "middle", "pinky", "ring", "thumb")
SMPLX_JOINTS = _BODY + tuple(
    f"{side}_{finger}{k}" for side in ("left", "right") for finger in _FINGERS for k in (1, 2, 3)
)
SMPLX_PARENTS = (
    -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15, 15,
    *[20 if k == 0 else 25 + 3 * f + k - 1 for f in range(5) for k in range(3)],
    *[21 if k == 0 else 40 + 3 * f + k - 1 for f in range(5) for k in range(3)],
)

JOINT_MAP = {
    "Hips": "pelvis", "Spine": "spine1", "Spine1": "spine2", "Spine2": "spine3",
    "Neck": "neck", "Head": "head",
    **{
        f"{side.title()}{t}": f"{side}_{s}"
        for side in ("left", "right")
        for t, s in (("Shoulder", "collar"), ("Arm", "shoulder"), ("ForeArm", "elbow"), ("Hand", "wrist"),
                     ("UpLeg", "hip"), ("Leg", "knee"), ("Foot", "ankle"), ("ToeBase", "foot"))
    },
    **{
        f"{side.title()}Hand{finger.title()}{k}": f"{side}_{finger}{k}"
        for side in ("left", "right") for finger in _FINGERS for k in (1, 2, 3)
    },
}

# Z-up (x, y, z) -> Y-up (x, z, -y), metres -> centimetres.
_Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def smplx_skeleton_from_bvh(path: str | Path) -> Skeleton:
    """SMPL-X rest skeleton (Y up, cm) from a BVH with SMPL-X joint names."""
    bvh = read_bvh(path)
    names = bvh.skeleton.names
    rest = bvh.skeleton.rest_positions() @ _Z_UP_TO_Y_UP.T * 100.0

    def find(joint: str) -> int:
        for candidate in (joint, f"{joint}_smplhf"):
            if candidate in names:
                return names.index(candidate)
        raise ValueError(f"{Path(path).name} lacks SMPL-X joint {joint!r}")

    pos = np.array([rest[find(n)] for n in SMPLX_JOINTS])
    offsets = np.array([pos[j] - (pos[p] if p >= 0 else 0.0) for j, p in enumerate(SMPLX_PARENTS)])
    ends = {SMPLX_JOINTS.index("head"): np.array([0.0, 18.0, 0.0])}
    for side in ("left", "right"):
        for finger in _FINGERS:
            j3 = SMPLX_JOINTS.index(f"{side}_{finger}3")
            ends[j3] = offsets[j3] * 0.8
    return Skeleton(SMPLX_JOINTS, SMPLX_PARENTS, offsets, ends, name="smplx")


def find_reference_bvh(near: Path) -> Path:
    for folder in (near.parent, *near.parents):
        hits = sorted(folder.glob("smplx_reference*.bvh"))
        if hits:
            return hits[0]
    raise FileNotFoundError(
        f"no smplx_reference*.bvh next to {near.name}: SMPL-X rest offsets are needed to import it"
    )


def smplx_source_pose(skeleton: Skeleton, poses: np.ndarray, trans: np.ndarray, fps: float) -> SourcePose:
    local = axis_angle_to_quat(poses.reshape(poses.shape[0], -1, 3)[:, : skeleton.num_joints])
    root = skeleton.offsets[0] + trans * 100.0
    pos, glob = forward_kinematics(skeleton, local, root)
    return SourcePose(skeleton, fps, pos, glob)


@lru_cache(maxsize=4)
def _calibrated(reference: str) -> tuple[Skeleton, Retargeter]:
    src = smplx_skeleton_from_bvh(reference)
    target = canonical_skeleton()
    rest = SourcePose(src, FPS, src.rest_positions()[None], np.tile([0.0, 0.0, 0.0, 1.0], (1, src.num_joints, 1)))
    # Both rigs have world-aligned rest frames: the correction is the swing between the
    # two rest bone directions, with no twist to guess.
    rt = calibrate(target, src, JOINT_MAP, rest, unmapped_local=relaxed_hands(target), twist_from_body=False)
    return src, rt


def load_smplx_npz(path: str | Path, reference_bvh: str | Path | None = None) -> tuple[SourcePose, Retargeter]:
    path = Path(path)
    ref = Path(reference_bvh) if reference_bvh else find_reference_bvh(path)
    src, rt = _calibrated(str(ref))
    with np.load(path, allow_pickle=False) as data:
        if "poses" not in data or "trans" not in data:
            raise ValueError(f"{path.name} is not an SMPL-X motion npz (needs 'poses' and 'trans')")
        poses = np.asarray(data["poses"], dtype=np.float64)
        trans = np.asarray(data["trans"], dtype=np.float64)
        fps = float(data["mocap_frame_rate"]) if "mocap_frame_rate" in data else FPS
    if poses.ndim != 2 or poses.shape[1] < 3 * 55 or trans.shape != (poses.shape[0], 3):
        raise ValueError(f"{path.name}: poses must be (T, 165) and trans (T, 3)")
    return smplx_source_pose(src, poses, trans, fps), rt


def import_smplx_npz(path: str | Path, reference_bvh: str | Path | None = None) -> Motion:
    path = Path(path)
    pose, rt = load_smplx_npz(path, reference_bvh)
    motion = rt(pose, name=path.stem)
    motion.meta.update({"source": "beat2"})
    return motion
