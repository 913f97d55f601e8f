"""Masked resampling of a seam (the paper's eq. 26), after the cross-fade of eq. 25.

The frames of a seam region are drawn again by the generator's own sampler while every frame
around them is held fixed by inpainting, so the region becomes motion the model finds
plausible *given both sides*: it starts where the previous piece ends and ends where the next
begins. The region is resampled inside one model window centred on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gesticulate.diffusion.sampler import Conditions, Generator

Array = NDArray[np.float32]


@dataclass(frozen=True)
class Region:
    """Timeline frames [start, stop) to draw again."""

    start: int
    stop: int


def window_around(region: Region, n_frames: int, window: int) -> int:
    """First frame of the model window that holds ``region`` as near its centre as the timeline allows."""
    centre = (region.start + region.stop) // 2
    return int(np.clip(centre - window // 2, 0, max(0, n_frames - window)))


def masked_resample(
    generator: Generator, features: Array, regions: list[Region], cond: Conditions, steps: int, rng: np.random.Generator,
) -> Array:
    """``features`` (T, D) normalised, with each region drawn again given everything outside it.

    Regions are done one after the other, so a later region sees the earlier ones' new frames.
    """
    out = np.array(features, dtype=np.float32, copy=True)
    n, dim = out.shape
    w = generator.cfg.window
    for region in regions:
        lo, hi = max(0, region.start), min(n, region.stop)
        if hi <= lo:
            continue
        start = window_around(Region(lo, hi), n, w)
        stop = min(n, start + w)
        known = np.zeros((w, dim), np.float32)
        known[: stop - start] = out[start:stop]
        mask = np.zeros(w, bool)
        mask[: stop - start] = True
        mask[lo - start : hi - start] = False
        win = generator.sample_window(known, mask, cond, start, steps, rng)
        out[lo:hi] = win[lo - start : hi - start]
    return out
