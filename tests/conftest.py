"""Shared fixtures: the real data folder beside the checkout, and small motions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import axis_angle_to_quat
from gesticulate.paths import default_data_root
from gesticulate.skeleton import Skeleton, canonical_skeleton


@pytest.fixture(scope="session")
def data_root() -> Path:
    root = default_data_root()
    if not (root / "bandai").is_dir():
        pytest.skip(f"real data not found at {root} (set GESTICULATE_DATA)")
    return root


@pytest.fixture(scope="session")
def skeleton() -> Skeleton:
    return canonical_skeleton()


def smooth_motion(skeleton: Skeleton, frames: int = 40, fps: float = 30.0, seed: int = 0, amplitude: float = 0.6) -> Motion:
    """A smooth, random but plausible-looking motion: sinusoidal axis-angle per joint."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames)[:, None, None] / fps
    freq = rng.uniform(0.3, 1.5, (1, skeleton.num_joints, 3))
    phase = rng.uniform(0, 2 * np.pi, (1, skeleton.num_joints, 3))
    aa = amplitude * np.sin(2 * np.pi * freq * t + phase)
    root = np.array(skeleton.offsets[0]) + np.stack([10 * np.sin(t[:, 0, 0]), 2 * np.cos(3 * t[:, 0, 0]), 5 * t[:, 0, 0]], -1)
    return Motion(skeleton, fps, root, axis_angle_to_quat(aa))
