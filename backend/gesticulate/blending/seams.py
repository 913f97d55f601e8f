"""Where the pieces are joined: each seam between generated motion and a unit, eq. 25 then eq. 26.

The stage after generation: the generator has drawn the timeline around the clips' cores, the
cross-fade blends each clip's ends into what was drawn, and the masked resampling redraws each
seam with everything around it fixed, so the join is motion the model finds plausible from both sides.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gesticulate.blending.clips import Clip
from gesticulate.blending.crossfade import crossfade_seams
from gesticulate.blending.resample import resample_seams
from gesticulate.diffusion.sampler import Conditions, Generator

Array = NDArray[np.float32]


@dataclass(frozen=True)
class SeamConfig:
    fade: int = 8  # h of eq. 25, frames
    resample: bool = True  # eq. 26; off gives the cross-fade alone (for the seam comparison)
    resample_steps: int = 10  # DDIM steps of each seam's resampling


def join_seams(
    generator: Generator, cond: Conditions, features: Array, clips: list[Clip], seed: Array | None, rng: np.random.Generator,
    config: SeamConfig = SeamConfig(),
) -> Array:
    """(T, D) normalised features with every clip's seams cross-faded and, by default, redrawn."""
    out = crossfade_seams(features, clips)
    if config.resample and clips:
        out = resample_seams(generator, cond, out, clips, seed, config.resample_steps, rng)
    return out


def seam_frames(clips: list[Clip]) -> list[int]:
    """Timeline frames where a generated piece meets a unit (for the smoothness measures)."""
    return [f for c in clips for f, h in ((c.start, c.fade_in), (c.stop, c.fade_out)) if h]
