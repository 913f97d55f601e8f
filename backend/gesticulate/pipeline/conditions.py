"""The generator's conditions for one take: speech features, word-aligned text, the style prompt.

Gestures go with speech, not with sound: where no word is spoken (pauses, or a take of music
or noise, in which the recogniser finds none) the speech features are held at one constant
"pause" value, so rhythm in background sound does not drive the arms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.features import normalize
from gesticulate.diffusion.sampler import Conditions
from gesticulate.style.gamma import auto_gamma
from gesticulate.text.encoder import TextEncoder
from gesticulate.text.frames import frame_text_features
from gesticulate.transcript.words import Word

SPEECH_PAD_S = 0.3  # around each word: the breath and the gesture's preparation belong to it


@dataclass(frozen=True)
class StyleChoice:
    gamma: float | None  # None: no style command
    inverted_prompt: str


def speech_frames(words: list[Word], n_frames: int, fps: float, pad: float = SPEECH_PAD_S) -> NDArray[np.bool_]:
    """Frames within ``pad`` seconds of a spoken word."""
    t = np.arange(n_frames) / fps
    mask = np.zeros(n_frames, bool)
    for w in words:
        mask |= (t >= w.start - pad) & (t < w.end + pad)
    return mask


def hold_pauses(features: NDArray, speaking: NDArray[np.bool_]) -> NDArray[np.float32]:
    """Normalised features with every frame outside speech set to their mean there (zero when nothing is spoken)."""
    out = np.asarray(features, np.float32).copy()
    quiet = ~speaking
    if quiet.all():
        out[:] = 0.0
    elif quiet.any():
        out[quiet] = out[quiet].mean(axis=0)
    return out


def choose_gamma(words: list[Word], style: str, gamma: float | None, encoder: TextEncoder) -> StyleChoice:
    """Eq. 24 from the transcript and the prompt; a given gamma overrides it."""
    if not style:
        return StyleChoice(None, "")
    report = auto_gamma(" ".join(w.text for w in words), style, encoder)
    return StyleChoice(report.gamma if gamma is None else float(gamma), report.inverted_prompt)


def build_conditions(
    raw_features: NDArray, words: list[Word], style: str, gamma: float | None, encoder: TextEncoder, fps: float,
) -> tuple[Conditions, StyleChoice]:
    n = len(raw_features)
    audio = hold_pauses(normalize(raw_features), speech_frames(words, n, fps))
    text = frame_text_features(words, n, fps, encoder) if words else None
    choice = choose_gamma(words, style, gamma, encoder)
    embedding = encoder.embed([style])[0] if style else None
    return Conditions(audio, text, embedding, 0.0 if choice.gamma is None else choice.gamma), choice
