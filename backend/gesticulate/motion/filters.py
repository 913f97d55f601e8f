"""Time-series helpers on per-frame arrays: nearest marked frame, smoothing, residual fades.

One place for them because sampling, pause settling and training-data pairing all filter
motion along time the same way; none of them is a diffusion concept.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def nearest_marked(mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """(T,): for every frame the index of the nearest frame where ``mask`` is set (at least one must be)."""
    n = len(mask)
    idx = np.arange(n)
    left = np.maximum.accumulate(np.where(mask, idx, -10 * n))
    right = np.minimum.accumulate(np.where(mask, idx, 10 * n)[::-1])[::-1]
    return np.where(idx - left <= right - idx, left, right)


def smooth_in_time(x: NDArray, sigma: float) -> NDArray:
    """(B, T, D) low-passed along time by a Gaussian of ``sigma`` frames (edges held); ``sigma`` 0 returns ``x``.

    Why: what the denoiser leaves of the noise at its last steps is nearly white in time, and
    real motion has little above a few hertz, so a short kernel removes jitter and keeps the gesture.
    """
    if sigma <= 0:
        return x
    radius = int(np.ceil(3 * sigma))
    taps = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    taps /= taps.sum()
    padded = np.concatenate([np.repeat(x[:, :1], radius, axis=1), x, np.repeat(x[:, -1:], radius, axis=1)], axis=1)
    n = x.shape[1]
    out = np.zeros(x.shape, dtype=np.result_type(x.dtype, np.float64))
    for k, w in enumerate(taps):
        out += w * padded[:, k : k + n]
    return out


def carry_residual(residual: NDArray, mask: NDArray[np.bool_], frames: int) -> NDArray:
    """(B, T, D): each frame gets the residual of its nearest masked frame, fading linearly to 0 over ``frames``."""
    out = np.zeros_like(residual)
    idx = np.arange(residual.shape[1])
    for b in range(residual.shape[0]):
        if not mask[b].any():
            continue
        nearest = nearest_marked(mask[b])
        weight = np.clip(1.0 - np.abs(idx - nearest) / frames, 0.0, 1.0)
        out[b] = residual[b, nearest] * weight[:, None]
    return out


def moving_average(x: NDArray, width: int) -> NDArray:
    """Centred mean over ``width`` frames along axis 0, edges held; O(T D) whatever the width."""
    half = width // 2
    padded = np.concatenate([np.repeat(x[:1], half + 1, axis=0), x, np.repeat(x[-1:], half, axis=0)])
    csum = np.cumsum(padded, axis=0, dtype=np.float64)
    return (csum[2 * half + 1 :] - csum[: -2 * half - 1]) / (2 * half + 1)
