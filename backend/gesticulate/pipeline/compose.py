"""Retrieved units on the timeline, and the generation that draws everything around them (METHOD.md part 4).

1. Each placed unit becomes a clip of known frames (``blending.clips``); only its core is held fixed.
2. The generator draws the whole timeline in overlapping windows, each seeded by the last
   frames of the one before, with the clip cores inpainted as known frames.

The seams are joined afterwards, as their own stage (``blending.seams``). All of it runs on the
generator's normalised feature vectors.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from gesticulate.blending.clips import Clip, known_frames
from gesticulate.constants import FPS
from gesticulate.diffusion.sampler import Conditions, Generator
from gesticulate.library.store import GestureLibrary
from gesticulate.retrieval.inference import Placement

Array = NDArray[np.float32]
Progress = Callable[[float], None]


def place_clips(
    placements: list[Placement], library: GestureLibrary, generator: Generator, n_frames: int, fade: int,
) -> list[Clip]:
    """The placements as clips of normalised features, cut to the timeline, one-third points kept in their cores."""
    clips: list[Clip] = []
    for p in placements:
        feats = generator.encode_motion(library.motion(p.unit))
        start = round(p.start * FPS)
        lo, hi = max(0, -start), min(len(feats), n_frames - start)
        if hi - lo < 3:
            continue
        feats, start = feats[lo:hi], start + lo
        # The cross-fade must end before the one-third point, which has to show the unit itself.
        h = max(1, min(fade, len(feats) // 3 - 1))
        # A clip on the first frame still fades in: from the seed pose the timeline starts in.
        clips.append(Clip(p, start, feats, h, h if start + len(feats) < n_frames else 0))
    return clips


def generate_around(
    generator: Generator, cond: Conditions, clips: list[Clip], n_frames: int, seed: Array | None, steps: int,
    rng: np.random.Generator, progress: Progress | None = None,
) -> Array:
    """(n_frames, D) normalised features: windows seeded by their predecessor, the clips' cores held fixed."""
    known, mask = known_frames(clips, n_frames, generator.feature_dim)
    return generator.sample_features(cond, n_frames, seed, steps, rng, known, mask, progress)
