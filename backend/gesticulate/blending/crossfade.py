"""Weighted cross-fade at each seam (the paper's eq. 25), on the generator's normalised features.

``M' = (1 - a) * generated + a * unit`` over the ``h`` frames where a clip fades in (and the
mirror image where it fades out), ``a`` a smoothstep from 0 to 1. The features' rotations are
6D vectors and the root channels are per-frame steps, so a linear blend of them is a valid
pose and never teleports the body.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gesticulate.blending.clips import Clip

Array = NDArray[np.float32]


def fade_weights(h: int) -> NDArray[np.float64]:
    """Smoothstep from 0 to 1 over ``h`` frames, excluding the ends (no duplicated frames)."""
    x = (np.arange(h) + 1.0) / (h + 1.0)
    return x * x * (3.0 - 2.0 * x)


def crossfade_seams(features: Array, clips: list[Clip]) -> Array:
    """Eq. 25 at each clip's ends: generated frames fade into the unit's frames and back."""
    out = features.copy()
    for c in clips:
        if c.fade_in:
            a = fade_weights(c.fade_in)[:, None]
            sl = slice(c.start, c.start + c.fade_in)
            out[sl] = (1.0 - a) * features[sl] + a * c.features[: c.fade_in]
        if c.fade_out:
            a = fade_weights(c.fade_out)[:, None]
            sl = slice(c.stop - c.fade_out, c.stop)
            out[sl] = (1.0 - a) * c.features[-c.fade_out :] + a * features[sl]
    return out
