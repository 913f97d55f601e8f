"""Forward kinematics: local joint rotations to global rotations and positions."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gesticulate.motion.rotations import quat_multiply, quat_rotate
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float64]


def global_rotations(skeleton: Skeleton, local: Array) -> Array:
    """``(..., J, 4)`` local quaternions to global (world) quaternions."""
    out = np.empty_like(local)
    for j, p in enumerate(skeleton.parents):
        out[..., j, :] = local[..., j, :] if p < 0 else quat_multiply(out[..., p, :], local[..., j, :])
    return out


def local_from_global(skeleton: Skeleton, glob: Array) -> Array:
    """Inverse of :func:`global_rotations`."""
    out = np.empty_like(glob)
    for j, p in enumerate(skeleton.parents):
        if p < 0:
            out[..., j, :] = glob[..., j, :]
        else:
            inv_parent = glob[..., p, :] * np.array([-1.0, -1.0, -1.0, 1.0])
            out[..., j, :] = quat_multiply(inv_parent, glob[..., j, :])
    return out


def forward_kinematics(
    skeleton: Skeleton, local: Array, root_position: Array | None = None
) -> tuple[Array, Array]:
    """Global joint positions ``(..., J, 3)`` and rotations ``(..., J, 4)``.

    ``root_position`` replaces the root's rest offset when given (per frame).
    """
    glob = global_rotations(skeleton, local)
    pos = np.empty((*local.shape[:-1], 3))
    for j, p in enumerate(skeleton.parents):
        if p < 0:
            pos[..., j, :] = skeleton.offsets[j] if root_position is None else root_position
        else:
            pos[..., j, :] = pos[..., p, :] + quat_rotate(glob[..., p, :], skeleton.offsets[j])
    return pos, glob


