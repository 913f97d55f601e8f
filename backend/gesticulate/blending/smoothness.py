"""How smooth a join is: joint accelerations near a seam against those of real motion (the bar seams are held to)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gesticulate.motion.motion import Motion

Array = NDArray[np.float64]


def joint_accelerations(motion: Motion) -> Array:
    """(T-2, J) magnitudes of the second difference of joint positions, cm/s^2."""
    pos = motion.positions()
    acc = (pos[2:] - 2.0 * pos[1:-1] + pos[:-2]) * motion.fps**2
    return np.linalg.norm(acc, axis=-1)


def reference_acceleration(motions: list[Motion], percentile: float = 99.0) -> float:
    """The ``percentile`` of joint accelerations over real motion (the smoothness bar)."""
    return float(np.percentile(np.concatenate([joint_accelerations(m).ravel() for m in motions]), percentile))


def peak_acceleration_near(motion: Motion, seams: list[int], radius: int = 5, joints: list[int] | None = None) -> float:
    """Largest joint acceleration (of ``joints``, default all) within ``radius`` frames of any seam frame."""
    acc = joint_accelerations(motion)
    if joints is not None:
        acc = acc[:, joints]
    peak = 0.0
    for s in seams:
        # acc[i] is centred on frame i + 1.
        lo, hi = max(0, s - radius - 1), min(acc.shape[0], s + radius)
        if hi > lo:
            peak = max(peak, float(acc[lo:hi].max()))
    return peak
