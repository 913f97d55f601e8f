from pathlib import Path

import numpy as np

from gesticulate.diffusion.representation import Normalizer, feature_dim, features_to_motion, motion_to_features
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
