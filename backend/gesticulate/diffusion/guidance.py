"""Guidance as a thin wrapper around the denoiser (METHOD.md eq. 23, plus optional audio guidance).

The sampler's loop never sees guidance: it calls one ``GuidedDenoiser`` per step, which runs the
denoiser once on a batch holding every condition set the guidance needs (the styled rows, the same
rows unstyled, the styled rows without speech) and blends their x0 predictions. Same spirit as
motion-diffusion-model's classifier-free sampling wrapper: the model stays a plain conditional
denoiser, guidance is a function of its outputs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gesticulate.style.gamma import guidance_blend

Denoise = Callable[[dict[str, np.ndarray]], np.ndarray]
# Columns of the denoiser's ``keep`` input: which conditions a row sees.
KEEP_AUDIO, KEEP_TEXT, KEEP_STYLE, KEEP_SEED = range(4)


@dataclass(frozen=True)
class Guidance:
    """What one sampling run guides: the style by eq. 23's gamma, the speech by ``audio`` (0: off)."""

    has_style: bool
    gamma: float = 0.0  # 0: the styled prediction, 1: no style, < 0: amplified style
    audio: float = 0.0

    @property
    def styled(self) -> bool:
        return self.has_style and self.gamma < 1.0

    @property
    def style_guided(self) -> bool:
        return self.styled and self.gamma != 0.0

    @property
    def copies(self) -> int:
        """Rows per window the denoiser runs: styled, then unstyled (style guidance), then speechless (audio guidance)."""
        return 1 + int(self.style_guided) + int(self.audio > 0)

    def keep(self, has_audio: bool, has_text: bool, has_seed: NDArray[np.bool_]) -> NDArray[np.float32]:
        """(copies * B, 4) keep flags for B windows, copy after copy."""
        keep = np.zeros((self.copies, len(has_seed), 4), np.float32)
        keep[..., KEEP_AUDIO] = has_audio
        keep[..., KEEP_TEXT] = has_text
        keep[..., KEEP_SEED] = has_seed
        keep[0, :, KEEP_STYLE] = self.styled
        if self.audio > 0:
            keep[-1, :, KEEP_AUDIO], keep[-1, :, KEEP_STYLE] = 0.0, self.styled
        return keep.reshape(-1, 4)

    def combine(self, pred: NDArray) -> NDArray:
        """The guided x0 from the (copies * B, ...) predictions."""
        n = len(pred) // self.copies
        x0 = guidance_blend(pred[:n], pred[n : 2 * n], self.gamma) if self.style_guided else pred[:n]
        if self.audio > 0:
            x0 = x0 + self.audio * (pred[:n] - pred[-n:])
        return x0


@dataclass(frozen=True)
class GuidedDenoiser:
    """x0 for B noisy windows at step ``t``: the denoiser on every guidance copy, blended."""

    denoise: Denoise
    guidance: Guidance
    conditions: dict[str, np.ndarray]  # the B windows' condition inputs, already tiled over the copies

    def __call__(self, x_t: NDArray, t: int) -> NDArray[np.float64]:
        copies = self.guidance.copies
        inputs = {**self.conditions, "x_t": np.tile(x_t.astype(np.float32), (copies, 1, 1)),
                  "t": np.full((copies * len(x_t),), t, dtype=np.int64)}
        return self.guidance.combine(self.denoise(inputs).astype(np.float64))
