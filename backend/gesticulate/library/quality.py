"""Motion checks for library units: finite values and no flips.

A flip is a joint whose local rotation jumps between two frames. The bound comes from
real capture: over all 384 Bandai Namco takes retargeted to the canonical skeleton, the
99.9th percentile of per-frame rotation steps of the 21 joints the capture drives is
23.9 degrees at 30 fps (measured by :func:`rotation_steps` in ``library build``, which
records the figure in the manifest). The bound is twice that, 48 degrees: well above
anything a person does in 1/30 s, far below the ~180 degree jump of a flipped quaternion
hemisphere or a twist wrapping round.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import quat_angle, quat_conjugate, quat_multiply

Array = NDArray[np.float64]

MEASURED_P999_DEG = 23.9
FLIP_BOUND_DEG = 2.0 * MEASURED_P999_DEG


def rotation_steps(rotations: Array) -> Array:
    """(T-1, J) angle in degrees between each joint's local rotation on consecutive frames."""
    rel = quat_multiply(quat_conjugate(rotations[:-1]), rotations[1:])
    return np.degrees(quat_angle(rel))


def max_rotation_step(motion: Motion) -> float:
    if motion.num_frames < 2:
        return 0.0
    return float(np.max(rotation_steps(motion.rotations)))


def is_clean(motion: Motion, bound: float = FLIP_BOUND_DEG) -> bool:
    finite = bool(np.all(np.isfinite(motion.rotations)) and np.all(np.isfinite(motion.root_positions)))
    return finite and max_rotation_step(motion) <= bound
