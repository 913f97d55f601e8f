"""Where nobody speaks, the generated motion settles: only its slow drift is kept.

The generator is trained on takes in which someone talks or acts all the time, so with
silent, noisy or musical input it keeps gesturing about as much as with speech (measured:
41 cm/s at the wrists in silence against 38 in real talk). A speaker at rest does not; each
frame is drawn towards a heavy low-pass of the motion by how far it lies from the nearest
spoken word, reaching it ``SETTLE_S`` seconds away, so gestures still rise and fade with speech.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gesticulate.motion.filters import moving_average, nearest_marked

SETTLE_S = 0.6  # from a word's edge (already padded by conditions.SPEECH_PAD_S) to full rest
SLOW_S = 1.0  # width of the moving average that keeps the slow drift (applied twice)


def rest_weights(speaking: NDArray[np.bool_], fps: float, settle_s: float = SETTLE_S) -> NDArray[np.float64]:
    """0 on speaking frames, rising linearly with the distance to the nearest one, 1 from ``settle_s`` on."""
    if not speaking.any():
        return np.ones(len(speaking))
    distance = np.abs(np.arange(len(speaking)) - nearest_marked(speaking)) / fps
    return np.clip(distance / settle_s, 0.0, 1.0)


def settling(speaking: NDArray[np.bool_], fixed: NDArray[np.bool_], fps: float) -> NDArray[np.bool_]:
    """The frames ``settle_pauses`` changes; every other frame it hands back as it got it, whatever its neighbours."""
    moved = rest_weights(speaking, fps) > 0
    moved[fixed] = False
    return moved


def settle_pauses(
    features: NDArray[np.float32], speaking: NDArray[np.bool_], fixed: NDArray[np.bool_], fps: float,
) -> NDArray[np.float32]:
    """(T, D) normalised features drawn to rest away from speech; ``fixed`` frames (retrieved units) are untouched."""
    weights = rest_weights(speaking, fps)
    weights[fixed] = 0.0
    if not weights.any():
        return features
    width = max(1, round(SLOW_S * fps))
    slow = moving_average(moving_average(features, width), width)
    return (features + weights[:, None] * (slow - features)).astype(np.float32)
