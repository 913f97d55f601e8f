"""Composition of one timeline from retrieved units and generated motion (METHOD.md part 4).

1. Each placed unit becomes a clip of known frames on the timeline; only its *core* (all but
   ``fade`` frames at each end) is held fixed.
2. The generator draws the whole timeline in overlapping windows, each seeded by the last
   frames of the one before, with the clip cores inpainted as known frames.
3. At each seam the generated frames and the unit's own frames are cross-faded over ``fade``
   frames (eq. 25), then the seam (the cross-fade and as many generated frames before it) is
   resampled with everything around it fixed (eq. 26).

All of it runs on the generator's normalised feature vectors (``diffusion.representation``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gesticulate.blending.crossfade import fade_weights
from gesticulate.blending.resample import Region, masked_resample
from gesticulate.diffusion.representation import motion_to_features
from gesticulate.diffusion.sampler import Conditions, Generator
from gesticulate.library.store import GestureLibrary
from gesticulate.motion.motion import resample
from gesticulate.pipeline.pauses import settle_pauses
from gesticulate.retrieval.inference import Placement

Array = NDArray[np.float32]
Progress = Callable[[float], None]


@dataclass(frozen=True)
class ComposeConfig:
    fade: int = 8  # h of eq. 25, frames
    resample_seams: bool = True  # eq. 26; off gives cross-fade alone (for the seam comparison)
    resample_steps: int = 10  # DDIM steps of each seam's resampling


@dataclass(frozen=True)
class Clip:
    """A unit's frames on the timeline: ``features[i]`` is timeline frame ``start + i``."""

    placement: Placement
    start: int
    features: Array
    fade_in: int  # frames cross-faded at the start
    fade_out: int

    @property
    def stop(self) -> int:
        return self.start + len(self.features)

    @property
    def core(self) -> tuple[int, int]:
        return self.start + self.fade_in, self.stop - self.fade_out

    @property
    def third(self) -> int:
        """Timeline frame of the unit's one-third point (the placement's anchor on its word)."""
        return self.start + len(self.features) // 3


def place_clips(
    placements: list[Placement], library: GestureLibrary, generator: Generator, n_frames: int, fade: int, fps: float = 30.0,
) -> list[Clip]:
    """The placements as clips of normalised features, cut to the timeline, one-third points kept in their cores."""
    clips: list[Clip] = []
    for p in placements:
        motion = library.motion(p.unit)
        if abs(motion.fps - fps) > 1e-6:
            motion = resample(motion, fps)
        feats = generator.normalizer.encode(motion_to_features(motion)).astype(np.float32)
        start = round(p.start * fps)
        lo, hi = max(0, -start), min(len(feats), n_frames - start)
        if hi - lo < 3:
            continue
        feats, start = feats[lo:hi], start + lo
        # The cross-fade must end before the one-third point, which has to show the unit itself.
        h = max(1, min(fade, len(feats) // 3 - 1))
        # A clip on the first frame still fades in: from the seed pose the timeline starts in.
        clips.append(Clip(p, start, feats, h, h if start + len(feats) < n_frames else 0))
    return clips


def known_frames(clips: list[Clip], n_frames: int, dim: int) -> tuple[Array, NDArray[np.bool_]]:
    known = np.zeros((n_frames, dim), np.float32)
    mask = np.zeros(n_frames, bool)
    for c in clips:
        a, b = c.core
        known[a:b] = c.features[a - c.start : b - c.start]
        mask[a:b] = True
    return known, mask


def generate_timeline(
    generator: Generator, cond: Conditions, known: Array, mask: NDArray[np.bool_], seed: Array | None, steps: int,
    rng: np.random.Generator, progress: Progress | None = None,
) -> Array:
    """(T, D) normalised features: windows seeded by their predecessor, ``known`` frames held where ``mask`` is set."""
    n = len(known)
    feats = generator.sample_features(cond, n, seed, steps, rng, known, mask, progress)
    return feats[len(feats) - n :]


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


def seam_regions(clips: list[Clip]) -> list[Region]:
    """Each cross-fade plus as many generated frames outside it: the frames eq. 26 draws again."""
    regions: list[Region] = []
    for c in clips:
        if c.fade_in:
            regions.append(Region(c.start - c.fade_in, c.start + c.fade_in))
        if c.fade_out:
            regions.append(Region(c.stop - c.fade_out, c.stop + c.fade_out))
    return regions


def seam_frames(clips: list[Clip]) -> list[int]:
    """Timeline frames where a generated piece meets a unit (for the smoothness measures)."""
    return [f for c in clips for f, h in ((c.start, c.fade_in), (c.stop, c.fade_out)) if h]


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


def compose(
    generator: Generator, cond: Conditions, n_frames: int, clips: list[Clip], seed: Array | None, steps: int,
    rng: np.random.Generator, config: ComposeConfig = ComposeConfig(),
    on_generate: Progress | None = None, on_blend: Progress | None = None, speaking: NDArray[np.bool_] | None = None,
    fps: float = 30.0,
) -> Array:
    """The whole timeline as normalised features: generation around the held units, then the seams.

    With ``speaking`` (per frame), the motion settles to rest away from speech (``pauses.settle_pauses``).
    """
    known, mask = known_frames(clips, n_frames, generator.feature_dim)
    feats = generate_timeline(generator, cond, known, mask, seed, steps, rng, on_generate)
    feats = crossfade_seams(feats, clips)
    if config.resample_seams and clips:
        feats = resample_seams(generator, cond, feats, clips, seed, config.resample_steps, rng)
    if speaking is not None:
        feats = settle_pauses(feats, speaking, mask, fps)
    if on_blend is not None:
        on_blend(1.0)
    return feats
