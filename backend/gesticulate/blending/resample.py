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

from gesticulate.blending.clips import Clip
from gesticulate.diffusion.sampler import Conditions, Generator

Array = NDArray[np.float32]


@dataclass(frozen=True)
class Region:
    """Timeline frames [start, stop) to draw again."""

    start: int
    stop: int


CONTEXT = 10  # frames held fixed on each side of a region inside its window, at least
MAX_BATCH = 16  # windows per model call: past this, batching saves little time and memory grows with the take


def window_around(region: Region, n_frames: int, window: int) -> int:
    """First frame of the model window that holds ``region`` as near its centre as the timeline allows."""
    centre = (region.start + region.stop) // 2
    return int(np.clip(centre - window // 2, 0, max(0, n_frames - window)))


def group_regions(regions: list[Region], window: int, context: int = CONTEXT) -> list[list[Region]]:
    """Sorted regions gathered so that each group fits one window with ``context`` frames around it."""
    groups: list[list[Region]] = []
    for r in regions:
        if groups and r.stop - groups[-1][0].start + 2 * context <= window:
            groups[-1].append(r)
        else:
            groups.append([r])
    return groups


def merge_regions(regions: list[Region]) -> list[Region]:
    """Overlapping or touching regions as one (two seams a few frames apart are one transition)."""
    merged: list[Region] = []
    for r in sorted(regions, key=lambda r: r.start):
        if merged and r.start <= merged[-1].stop:
            merged[-1] = Region(merged[-1].start, max(merged[-1].stop, r.stop))
        else:
            merged.append(r)
    return merged


def masked_resample(
    generator: Generator, features: Array, regions: list[Region], cond: Conditions, steps: int, rng: np.random.Generator,
) -> Array:
    """``features`` (T, D) normalised, with each region drawn again given everything outside it.

    Regions that fit one model window share it; windows are sampled in batches, each seeing
    the frames outside its regions as they were before resampling.
    """
    out = np.array(features, dtype=np.float32, copy=True)
    n, dim = out.shape
    w = generator.cfg.window
    spans = [Region(max(0, r.start), min(n, r.stop)) for r in merge_regions(regions)]
    groups = group_regions([r for r in spans if r.stop > r.start], w)
    if not groups:
        return out
    before = out.copy()  # every window sees the frames as they were before any resampling
    for first in range(0, len(groups), MAX_BATCH):
        batch = groups[first : first + MAX_BATCH]
        starts = [window_around(Region(g[0].start, g[-1].stop), n, w) for g in batch]
        known = np.zeros((len(batch), w, dim), np.float32)
        mask = np.zeros((len(batch), w), bool)
        for b, (group, start) in enumerate(zip(batch, starts, strict=True)):
            stop = min(n, start + w)
            known[b, : stop - start] = before[start:stop]
            mask[b, : stop - start] = True
            for r in group:
                mask[b, r.start - start : r.stop - start] = False
        wins = generator.sample_windows(known, mask, cond, starts, steps, rng)
        for b, (group, start) in enumerate(zip(batch, starts, strict=True)):
            for r in group:
                out[r.start : r.stop] = wins[b, r.start - start : r.stop - start]
    return out


def seam_regions(clips: list[Clip]) -> list[Region]:
    """Each cross-fade plus as many generated frames outside it: the frames eq. 26 draws again."""
    regions: list[Region] = []
    for c in clips:
        if c.fade_in:
            regions.append(Region(c.start - c.fade_in, c.start + c.fade_in))
        if c.fade_out:
            regions.append(Region(c.stop - c.fade_out, c.stop + c.fade_out))
    return regions


def resample_seams(
    generator: Generator, cond: Conditions, features: Array, clips: list[Clip], seed: Array | None, steps: int,
    rng: np.random.Generator,
) -> Array:
    """Eq. 26 on every seam; the seed frames go in front, so a seam on the first frames still starts from them."""
    regions = seam_regions(clips)
    if seed is None:
        return masked_resample(generator, features, regions, cond, steps, rng)
    s = len(seed)
    # The seed frames themselves are never redrawn: a region reaching before frame 0 starts at it.
    shifted = [Region(max(r.start, 0) + s, r.stop + s) for r in regions]
    full = masked_resample(generator, np.concatenate([seed, features]), shifted, cond.delayed(s), steps, rng)
    return full[s:]
