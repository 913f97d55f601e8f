"""Motion <-> the feature vectors the diffusion model works on, and their normalisation.

Per frame: root velocity in the ground plane (x, z; per frame, skeleton units), root height,
then the 6D rotation (Zhou et al.) of every joint of the canonical skeleton. All 52 joints
are kept: Bandai's styles live as much in posture and legs (old, tired, giant) as in the
arms, and BEAT2 brings real finger motion; Bandai's fingers are constant and their tiny
std is floored so that they cost nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.constants import FPS
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import quat_to_6d, sixd_to_quat
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float64]
ROOT_DIMS = 3
ROOT_VELOCITY = slice(0, 2)  # the channels of the root's ground-plane step per frame


def feature_dim(skeleton: Skeleton) -> int:
    return ROOT_DIMS + 6 * skeleton.num_joints


def joint_channels(joint: int) -> slice:
    """The feature channels of one joint's 6D rotation."""
    return slice(ROOT_DIMS + 6 * joint, ROOT_DIMS + 6 * (joint + 1))


def upper_body_channels(skeleton: Skeleton) -> NDArray[np.bool_]:
    """(D,): the feature channels of the spine and everything above it (arms, hands, head).

    What a retrieved unit contributes: its legs, hips and root path stay the generated motion's,
    so a gesture never changes the stance the body is in.
    """
    mask = np.zeros(feature_dim(skeleton), bool)
    for j in skeleton.subtree(skeleton.index("Spine")):
        mask[joint_channels(j)] = True
    return mask


def motion_to_features(motion: Motion) -> Array:
    """(T, 3 + 6 J): root dx, dz, height, then 6D per joint."""
    root = motion.root_positions
    vel = np.zeros((motion.num_frames, 2))
    if motion.num_frames > 1:
        vel[1:] = root[1:, [0, 2]] - root[:-1, [0, 2]]
        vel[0] = vel[1]
    sixd = quat_to_6d(motion.rotations).reshape(motion.num_frames, -1)
    return np.concatenate([vel, root[:, 1:2], sixd], axis=1)


def features_to_motion(
    features: Array, skeleton: Skeleton, fps: float = FPS, start_xz: Array | None = None, meta: dict | None = None
) -> Motion:
    """Invert ``motion_to_features``; the ground-plane path is integrated from ``start_xz``."""
    features = np.asarray(features, dtype=np.float64)
    n = features.shape[0]
    xz = np.zeros(2) if start_xz is None else np.asarray(start_xz, dtype=np.float64)
    root = np.zeros((n, 3))
    # Frame 0's velocity is a copy of frame 1's, so the path starts at start_xz itself.
    path = xz + np.cumsum(np.concatenate([np.zeros((1, 2)), features[1:, :2]]), axis=0)
    root[:, [0, 2]] = path
    root[:, 1] = features[:, 2]
    sixd = features[:, ROOT_DIMS:].reshape(n, skeleton.num_joints, 6)
    # In pieces: the conversion's temporaries would otherwise grow with the take (10 min: ~250 MB).
    quats = np.concatenate([sixd_to_quat(sixd[i : i + 3000]) for i in range(0, n, 3000)]) if n else sixd_to_quat(sixd)
    return Motion(skeleton, fps, root, quats, dict(meta or {}))


@dataclass
class Normalizer:
    mean: Array
    std: Array

    @classmethod
    def fit(cls, features: Array, floor: float = 1e-2) -> Normalizer:
        # The floor keeps constant channels (Bandai's fingers) from exploding when divided.
        return cls(features.mean(axis=0), np.maximum(features.std(axis=0), floor))

    def encode(self, x: Array) -> Array:
        return (x - self.mean) / self.std

    def decode(self, z: Array) -> Array:
        return z * self.std + self.mean

    def save(self, path: Path) -> None:
        np.savez(path, mean=self.mean.astype(np.float32), std=self.std.astype(np.float32))

    @classmethod
    def load(cls, path: Path) -> Normalizer:
        with np.load(path) as data:
            return cls(data["mean"].astype(np.float64), data["std"].astype(np.float64))


@dataclass
class MotionBasis:
    """The normalised features as fewer coordinates for the denoiser, and back: principal axes of the training motion.

    Why: a denoiser whose trunk is narrower than the features can only change its prediction in
    as many directions as it has channels, so the noise in the rest passes through untouched
    (measured for issue #5). The axes are found in rotation units (each 6D channel weighted by
    its own spread, the root by ``ROOT_WEIGHT``), so that they keep the joints that turn most,
    not every channel equally. ``encode`` centres, projects and scales; ``decode`` inverts it
    up to the dropped axes.
    """

    center: Array  # (D,) in normalised units
    encoder: Array  # (D, K)
    decoder: Array  # (K, D)

    ROOT_WEIGHT = 0.3  # the root's normalised channels weigh as much as a joint's widest 6D channel

    @property
    def dims(self) -> int:
        return int(self.encoder.shape[1])

    @classmethod
    def fit(
        cls, normalised: Array, normalizer: Normalizer, dims: int, whiten: bool = True, frame_weights: Array | None = None
    ) -> MotionBasis:
        """Principal axes of ``normalised`` (N, D); ``whiten`` gives every axis unit variance, else all one scale.

        ``frame_weights`` (N,) lets a small source (the one speech take among many styled ones) count for more.
        """
        p = np.full(len(normalised), 1.0 / len(normalised)) if frame_weights is None else frame_weights / frame_weights.sum()
        weight = normalizer.std.copy()
        weight[:ROOT_DIMS] = cls.ROOT_WEIGHT
        center = p @ normalised
        u = (normalised - center) * weight
        values, vectors = np.linalg.eigh((u * p[:, None]).T @ u)
        order = np.argsort(values)[::-1][:dims]
        values, vectors = np.maximum(values[order], 1e-12), vectors[:, order]
        scale = np.sqrt(values) if whiten else np.full(dims, np.sqrt(values.mean()))
        return cls(center, weight[:, None] * vectors / scale, scale[:, None] * vectors.T / weight)

    def encode(self, z: Array) -> Array:
        return (z - self.center) @ self.encoder

    def decode(self, y: Array) -> Array:
        return y @ self.decoder + self.center

    def save(self, path: Path) -> None:
        np.savez(path, center=self.center.astype(np.float32), encoder=self.encoder.astype(np.float32),
                 decoder=self.decoder.astype(np.float32))

    @classmethod
    def load(cls, path: Path) -> MotionBasis:
        with np.load(path) as data:
            return cls(data["center"].astype(np.float64), data["encoder"].astype(np.float64), data["decoder"].astype(np.float64))
