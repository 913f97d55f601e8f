from pathlib import Path

import numpy as np

from gesticulate.diffusion.representation import MotionBasis, Normalizer, feature_dim, features_to_motion, motion_to_features
from gesticulate.skeleton import Skeleton
from tests.conftest import smooth_motion


def test_features_round_trip_to_the_same_pose_and_path(skeleton: Skeleton) -> None:
    motion = smooth_motion(skeleton, frames=50)
    feats = motion_to_features(motion)
    assert feats.shape == (50, feature_dim(skeleton)) == (50, 315)
    back = features_to_motion(feats, skeleton, 30.0, motion.root_positions[0, [0, 2]])
    np.testing.assert_allclose(back.positions(), motion.positions(), atol=1e-8)


def test_velocity_channels_are_per_frame_steps(skeleton: Skeleton) -> None:
    motion = smooth_motion(skeleton, frames=10)
    feats = motion_to_features(motion)
    np.testing.assert_allclose(feats[5, :2], motion.root_positions[5, [0, 2]] - motion.root_positions[4, [0, 2]])
    np.testing.assert_allclose(feats[:, 2], motion.root_positions[:, 1])


def test_normalizer_floors_constant_channels_and_saves(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.standard_normal((100, 3)) * 4 + 2, np.ones((100, 1))], axis=1)
    norm = Normalizer.fit(x)
    z = norm.encode(x)
    np.testing.assert_allclose(z[:, :3].std(axis=0), 1.0, atol=1e-6)
    assert np.abs(z[:, 3]).max() < 1e-9
    norm.save(tmp_path / "n.npz")
    again = Normalizer.load(tmp_path / "n.npz")
    np.testing.assert_allclose(again.decode(z), x, atol=1e-4)


def _low_rank_features(rng: np.random.Generator, n: int = 400, d: int = 30, rank: int = 5) -> np.ndarray:
    spread = 2.0 ** -np.arange(rank)  # axes of clearly different extent, as in real motion
    return (rng.standard_normal((n, rank)) * spread) @ rng.standard_normal((rank, d)) * 0.2 + rng.standard_normal(d)


def test_basis_keeps_motion_that_lies_on_its_axes_and_saves(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    raw = _low_rank_features(rng)
    norm = Normalizer.fit(raw)
    z = norm.encode(raw)
    basis = MotionBasis.fit(z, norm, dims=5)
    y = basis.encode(z)
    assert y.shape == (400, 5)
    np.testing.assert_allclose(basis.decode(y), z, atol=1e-8)
    # Whitened: every axis has unit variance, as the noise schedule expects.
    np.testing.assert_allclose(y.std(axis=0), 1.0, atol=1e-6)
    basis.save(tmp_path / "basis.npz")
    np.testing.assert_allclose(MotionBasis.load(tmp_path / "basis.npz").decode(y), z, atol=1e-4)


def test_basis_drops_the_least_moving_axes_first() -> None:
    rng = np.random.default_rng(1)
    raw = _low_rank_features(rng, rank=8)
    norm = Normalizer.fit(raw)
    z = norm.encode(raw)
    errors = [np.abs(MotionBasis.fit(z, norm, k).decode(MotionBasis.fit(z, norm, k).encode(z)) - z).mean() for k in (2, 4, 8)]
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-8
    unwhitened = MotionBasis.fit(z, norm, 4, whiten=False).encode(z)
    assert unwhitened.std(axis=0)[0] > 1.5 * unwhitened.std(axis=0)[-1]  # one scale for all: the main axes stay wider


def test_basis_frame_weights_count_like_repeated_frames() -> None:
    rng = np.random.default_rng(2)
    big, small = _low_rank_features(rng, n=300), _low_rank_features(rng, n=30) + 1.0
    raw = np.concatenate([big, small])
    norm = Normalizer.fit(raw)
    weighted = MotionBasis.fit(norm.encode(raw), norm, 4, frame_weights=np.r_[np.ones(300), np.full(30, 10.0)])
    repeated = MotionBasis.fit(norm.encode(np.concatenate([big] + [small] * 10)), norm, 4)
    z = norm.encode(small)
    np.testing.assert_allclose(weighted.decode(weighted.encode(z)), repeated.decode(repeated.encode(z)), atol=1e-6)
