"""Automatic guidance weight gamma (METHOD.md eq. 24) and the guidance blend (eq. 23).

``gamma = omega (1 - cos(E(T), E(P_inv))) + (1 - omega) sim(T, P_inv)`` with MiniLM standing
in for both CLIP and SimCSE (so both similarities are one cosine). The more the transcript
agrees with the inverted prompt, the larger gamma and the weaker the prompted style.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gesticulate.style.invert import invert_prompt
from gesticulate.text.encoder import TextEncoder, cosine

OMEGA = 0.2


@dataclass(frozen=True)
class GammaReport:
    gamma: float
    inverted_prompt: str
    similarity: float


def auto_gamma(transcript: str, prompt: str, encoder: TextEncoder, omega: float = OMEGA) -> GammaReport:
    inverted = invert_prompt(prompt)
    if not transcript.strip() or not prompt.strip():
        # Nothing to conflict with: the style applies as eq. 24 gives for unrelated texts.
        return GammaReport(float(np.clip(omega, 0.0, 1.0)), inverted, 0.0)
    e_t, e_inv = encoder.embed([transcript, inverted])
    sim = cosine(e_t, e_inv)
    gamma = omega * (1.0 - sim) + (1.0 - omega) * sim
    return GammaReport(float(np.clip(gamma, 0.0, 1.0)), inverted, sim)


def guidance_blend(pred_styled: NDArray, pred_unstyled: NDArray, gamma: float) -> NDArray:
    """Eq. 23, on the model's x0 predictions (linear in eps, so the same blend)."""
    return (1.0 - gamma) * pred_styled + gamma * pred_unstyled
