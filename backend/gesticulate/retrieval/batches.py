"""Model inputs from the cached data: augmentation, cropping and padding (numpy)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.features import normalize
from gesticulate.constants import FPS
from gesticulate.retrieval.augment import AugmentConfig, augment_speech, stretch_index, take
from gesticulate.retrieval.data import RetrievalData, spread_words
from gesticulate.text.frames import frame_word_vectors
from gesticulate.transcript.words import Word


@dataclass
class Batch:
    audio: NDArray[np.float32]  # (B, T, 44)
    text: NDArray[np.float32]  # (B, T, 384)
    sentence: NDArray[np.float32]  # (B, 384)
    motion: NDArray[np.float32]  # (B, T, D)
    valid: NDArray[np.bool_]  # (B, T)
    units: NDArray[np.int64]
    types: NDArray[np.int64]


@dataclass(frozen=True)
class MotionStats:
    """Standardisation, then a fixed PCA basis: 316 raw channels are mostly redundant (finger joints move
    together), and projecting them first makes the motion convolutions several times cheaper on CPU."""

    mean: NDArray[np.float32]
    std: NDArray[np.float32]
    basis: NDArray[np.float32] | None = None  # (raw dim, reduced dim)

    @staticmethod
    def of(motions: list[NDArray], dims: int | None = None) -> MotionStats:
        x = np.concatenate(motions).astype(np.float32)
        mean, std = x.mean(0), np.maximum(x.std(0), 1e-2).astype(np.float32)
        if not dims:
            return MotionStats(mean, std)
        z = (x[:: max(1, len(x) // 20000)] - mean) / std
        _, sv, vt = np.linalg.svd(z, full_matrices=False)
        # Scale each component to unit variance so the network sees standardised inputs.
        basis = (vt[:dims].T / np.maximum(sv[:dims] / np.sqrt(len(z)), 1e-3)).astype(np.float32)
        return MotionStats(mean, std, basis)

    def apply(self, m: NDArray) -> NDArray[np.float32]:
        z = (np.asarray(m, np.float32) - self.mean) / self.std
        return (z if self.basis is None else z @ self.basis).astype(np.float32)


def pad(arrays: list[NDArray], length: int) -> NDArray[np.float32]:
    out = np.zeros((len(arrays), length, arrays[0].shape[1]), dtype=np.float32)
    for i, a in enumerate(arrays):
        out[i, : len(a)] = a
    return out


def sample(
    data: RetrievalData, item: int, stats: MotionStats, rng: np.random.Generator | None,
    aug: AugmentConfig | None, crop: int | None, word_drop: float = 0.25,
    audio: NDArray | None = None, words: list[Word] | None = None, word_vecs: NDArray | None = None,
    sentence: NDArray | None = None,
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """(audio, text frames, sentence embedding, motion) of one item; augmented when ``rng`` is given."""
    it = data.items[item]
    a = (data.audio[item] if audio is None else audio).astype(np.float32)
    m = stats.apply(data.motion[it.unit])
    n = min(len(a), len(m))
    a, m = a[:n], m[:n]
    ws = data.words[item] if words is None else words
    vecs = data.word_vecs[data.sentence_of[item]] if word_vecs is None else word_vecs
    sent = np.asarray(data.sent_emb[data.sentence_of[item]] if sentence is None else sentence, np.float32)
    scale = 1.0
    if rng is not None and aug is not None:
        if data.alt_texts and ws and rng.random() < aug.p_alt_text:
            # Few distinct training sentences per type: now and then the unit's library text (description, gloss
            # or keywords) stands in for the sentence, spread over the same voiced span, so that the speech tower
            # learns the type's meaning rather than its three sentences.
            k = int(rng.integers(len(data.alt_texts[it.unit])))
            ws = spread_words(data.alt_texts[it.unit][k], (ws[0].start, ws[-1].end))
            vecs, sent = data.alt_vecs[it.unit][k], data.alt_emb[it.unit][k].astype(np.float32)
        if rng.random() < aug.p_speed:
            scale = float(rng.uniform(*aug.speed))
            idx = stretch_index(n, scale)
            a, m = take(a, idx), take(m, idx)
        a = augment_speech(a, aug, rng)
        if len(vecs):
            rms = np.sqrt((vecs**2).mean(1, keepdims=True))
            vecs = vecs + aug.word_noise * rms * rng.normal(size=vecs.shape).astype(np.float32)
            if word_drop > 0:
                vecs = vecs * (rng.random(len(vecs)) >= word_drop)[:, None]  # stands in for ASR misses
    ws = [Word(w.text, w.start / scale, w.end / scale) for w in ws]
    t = frame_word_vectors(ws, vecs, len(a), FPS) if len(vecs) else np.zeros((len(a), 384), np.float32)
    a = normalize(a)
    if crop is not None and len(a) > crop:
        s = int(rng.integers(0, len(a) - crop + 1)) if rng is not None else (len(a) - crop) // 2
        a, t, m = a[s : s + crop], t[s : s + crop], m[s : s + crop]
    if rng is not None and aug is not None:
        sent = sent + rng.normal(0.0, aug.sentence_noise, sent.shape).astype(np.float32)
        sent = sent / max(float(np.linalg.norm(sent)), 1e-6)
    return a, t, sent, m


def make_batch(
    data: RetrievalData, items: list[int], stats: MotionStats, rng: np.random.Generator | None,
    aug: AugmentConfig | None, crop: int | None,
) -> Batch:
    parts = [sample(data, i, stats, rng, aug, crop) for i in items]
    length = max(len(p[0]) for p in parts)
    valid = np.zeros((len(items), length), dtype=bool)
    for i, p in enumerate(parts):
        valid[i, : len(p[0])] = True
    return Batch(
        audio=pad([p[0] for p in parts], length), text=pad([p[1] for p in parts], length),
        sentence=np.stack([p[2] for p in parts]), motion=pad([p[3] for p in parts], length), valid=valid,
        units=np.array([data.items[i].unit for i in items], dtype=np.int64),
        types=data.type_of[[data.items[i].unit for i in items]],
    )


def unique_unit_batches(data: RetrievalData, items: list[int], batch: int, rng: np.random.Generator) -> list[list[int]]:
    """One epoch of batches in which no unit appears twice (a repeat would be a false negative).

    Items are bucketed by length inside random chunks, so that a batch pads little.
    """
    order = rng.permutation(items).tolist()
    chunk = 12 * batch
    batches: list[list[int]] = []
    for c in range(0, len(order), chunk):
        part = sorted(order[c : c + chunk], key=lambda i: len(data.audio[i]))
        batches += _pack(data, part, batch)
    return [batches[k] for k in rng.permutation(len(batches))]


def _pack(data: RetrievalData, pending: list[int], batch: int) -> list[list[int]]:
    batches: list[list[int]] = []
    while pending:
        seen: set[int] = set()
        cur, rest = [], []
        for i in pending:
            u = data.items[i].unit
            if u in seen or len(cur) >= batch:
                rest.append(i)
            else:
                seen.add(u)
                cur.append(i)
        if len(cur) < 2:
            break
        batches.append(cur)
        pending = rest
    return batches
