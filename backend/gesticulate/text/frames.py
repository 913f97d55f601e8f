"""Word-aligned text features at the motion frame rate."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gesticulate.text.encoder import EMBED_DIM, TextEncoder
from gesticulate.transcript.words import Word

__all__ = ["Word", "frame_text_features"]


def frame_text_features(words: list[Word], n_frames: int, fps: float, encoder: TextEncoder) -> NDArray[np.float32]:
    """(n_frames, 384): each frame carries the vector of the word spoken at its time, zero in silence."""
    out = np.zeros((n_frames, EMBED_DIM), dtype=np.float32)
    spoken = [w for w in words if w.text.strip()]
    if not spoken:
        return out
    vectors = encoder.word_features([w.text for w in spoken])
    times = np.arange(n_frames) / fps
    for w, v in zip(spoken, vectors, strict=True):
        out[(times >= w.start) & (times < w.end)] = v
    return out
