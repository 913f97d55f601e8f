"""Weighted cross-fade of two motion pieces over ``h`` frames (the paper's eq. 25).

``M' = (1 - a) * S_prev[-h:] + a * S_next[:h]`` with ``a`` rising from 0 to 1; for
rotations the blend is a slerp, for the root a lerp. The next piece's root is first moved
so that it starts where the previous piece's overlap starts (on the floor plane), so a
join never teleports the body.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import quat_continuous, quat_slerp

Array = NDArray[np.float64]


def fade_weights(h: int) -> Array:
    """Smoothstep from 0 to 1 over ``h`` frames, excluding the ends (no duplicated frames)."""
    x = (np.arange(h) + 1.0) / (h + 1.0)
    return x * x * (3.0 - 2.0 * x)


def align_root(prev: Motion, nxt: Motion, h: int) -> Motion:
    """``nxt`` shifted on the floor plane so its first frame sits on ``prev``'s frame ``-h``."""
    shift = prev.root_positions[-h] - nxt.root_positions[0]
    shift[1] = 0.0
    return Motion(nxt.skeleton, nxt.fps, nxt.root_positions + shift, nxt.rotations, dict(nxt.meta))


def crossfade(prev: Motion, nxt: Motion, h: int) -> Motion:
    """``prev`` then ``nxt``, overlapping by ``h`` frames: ``len(prev) + len(nxt) - h`` frames."""
    if prev.skeleton.names != nxt.skeleton.names or abs(prev.fps - nxt.fps) > 1e-9:
        raise ValueError("pieces must share skeleton and frame rate")
    h = int(min(h, prev.num_frames, nxt.num_frames))
    if h <= 0:
        return concatenate([prev, nxt])
    nxt = align_root(prev, nxt, h)
    a = fade_weights(h)
    q_prev = prev.rotations[-h:]
    q_next = nxt.rotations[:h]
    blended_q = quat_slerp(q_prev, q_next, np.broadcast_to(a[:, None], q_prev.shape[:-1]))
    blended_root = (1.0 - a[:, None]) * prev.root_positions[-h:] + a[:, None] * nxt.root_positions[:h]
    rot = np.concatenate([prev.rotations[:-h], blended_q, nxt.rotations[h:]], axis=0)
    root = np.concatenate([prev.root_positions[:-h], blended_root, nxt.root_positions[h:]], axis=0)
    return Motion(prev.skeleton, prev.fps, root, quat_continuous(rot, axis=0), dict(prev.meta))


def concatenate(pieces: list[Motion]) -> Motion:
    """Pieces end to end with no blending (each root continued from the last)."""
    if not pieces:
        raise ValueError("nothing to concatenate")
    out = pieces[0]
    for piece in pieces[1:]:
        shift = out.root_positions[-1] - piece.root_positions[0]
        shift[1] = 0.0
        out = Motion(
            out.skeleton, out.fps,
            np.concatenate([out.root_positions, piece.root_positions + shift]),
            np.concatenate([out.rotations, piece.rotations]), dict(out.meta),
        )
    return out
