"""Word-aligned text features at the motion frame rate."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gesticulate.text.encoder import EMBED_DIM, TextEncoder
from gesticulate.transcript.words import Word

__all__ = ["Word", "frame_text_features", "frame_word_vectors"]


def frame_text_features(words: list[Word], n_frames: int, fps: float, encoder: TextEncoder) -> NDArray[np.float32]:
    """(n_frames, 384): each frame carries the vector of the word spoken at its time, zero in silence."""
    spoken = [w for w in words if w.text.strip()]
    if not spoken:
        return np.zeros((n_frames, EMBED_DIM), dtype=np.float32)
    return frame_word_vectors(spoken, encoder.word_features([w.text for w in spoken]), n_frames, fps)


def frame_word_vectors(words: list[Word], vectors: NDArray, n_frames: int, fps: float) -> NDArray[np.float32]:
    """(n_frames, D): the vector of the word spoken at each frame's time (``vectors[i]`` for ``words[i]``), zero in silence."""
    out = np.zeros((n_frames, vectors.shape[1] if vectors.ndim == 2 else EMBED_DIM), dtype=np.float32)
    times = np.arange(n_frames) / fps
    for w, v in zip(words, vectors, strict=False):
        out[(times >= w.start) & (times < w.end)] = v
    return out
