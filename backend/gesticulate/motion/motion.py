"""The motion type: root translation plus per-joint local rotations on a skeleton."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from gesticulate.constants import FPS
from gesticulate.motion.kinematics import forward_kinematics
from gesticulate.motion.rotations import quat_continuous, quat_normalize, quat_slerp
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float64]


@dataclass
class Motion:
    """``root_positions`` (T, 3) in skeleton units; ``rotations`` (T, J, 4) local xyzw."""

    skeleton: Skeleton
    fps: float
    root_positions: Array
    rotations: Array
    meta: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.root_positions = np.asarray(self.root_positions, dtype=np.float64)
        self.rotations = np.asarray(self.rotations, dtype=np.float64)
        t = self.rotations.shape[0]
        if self.rotations.shape != (t, self.skeleton.num_joints, 4):
            raise ValueError(
                f"rotations must be (T, {self.skeleton.num_joints}, 4), got {self.rotations.shape}"
            )
        if self.root_positions.shape != (t, 3):
            raise ValueError(f"root_positions must be ({t}, 3), got {self.root_positions.shape}")
        if self.fps <= 0:
            raise ValueError("fps must be positive")

    @property
    def num_frames(self) -> int:
        return int(self.rotations.shape[0])

    @property
    def duration(self) -> float:
        return self.num_frames / self.fps

    def positions(self) -> Array:
        """Global joint positions (T, J, 3)."""
        return forward_kinematics(self.skeleton, self.rotations, self.root_positions)[0]

    def slice(self, start: int, stop: int) -> Motion:
        return Motion(
            self.skeleton, self.fps, self.root_positions[start:stop].copy(),
            self.rotations[start:stop].copy(), dict(self.meta),
        )


def resample(motion: Motion, fps: float = FPS) -> Motion:
    """Resample to ``fps``: slerp between the two nearest frames, lerp for the root.

    The result covers the same time span: frame ``i`` is at ``i / fps`` seconds.
    """
    if motion.num_frames < 2 or abs(motion.fps - fps) < 1e-9:
        return Motion(motion.skeleton, fps, motion.root_positions.copy(), motion.rotations.copy(), dict(motion.meta))
    span = (motion.num_frames - 1) / motion.fps
    n_out = int(np.floor(span * fps + 1e-6)) + 1
    src = np.arange(n_out) * (motion.fps / fps)
    lo = np.minimum(np.floor(src).astype(int), motion.num_frames - 2)
    frac = src - lo
    rot = quat_continuous(motion.rotations, axis=0)
    q = quat_slerp(rot[lo], rot[lo + 1], np.broadcast_to(frac[:, None], rot[lo].shape[:-1]))
    root = motion.root_positions[lo] * (1 - frac[:, None]) + motion.root_positions[lo + 1] * frac[:, None]
    return Motion(motion.skeleton, fps, root, quat_normalize(q), dict(motion.meta))


def mirror(motion: Motion) -> Motion:
    """Swap left and right and reflect through the body's sagittal plane (x -> -x).

    Reflecting a rotation across the YZ plane keeps its x component and negates y and z
    (for world-aligned joint frames); the root translation flips its x.
    """
    perm = np.array(motion.skeleton.mirror or range(motion.skeleton.num_joints))
    rot = motion.rotations[:, perm].copy()
    rot[..., 1:3] *= -1.0
    root = motion.root_positions.copy()
    root[:, 0] *= -1.0
    meta = dict(motion.meta, mirrored=not motion.meta.get("mirrored", False))
    return Motion(motion.skeleton, motion.fps, root, rot, meta)
