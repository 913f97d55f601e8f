"""Model inputs from the cached data: pairing with a unit, augmentation, cropping and padding (numpy).

A speech clip is paired at each draw with a unit of its type (one of the units whose length is
nearest the clip's, so the stretch stays small) and its features are stretched to the unit's
length; neutral clips have no unit and train only the null class.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.features import normalize
from gesticulate.constants import FPS
from gesticulate.retrieval.augment import AugmentConfig, augment_speech, stretch_index, take
from gesticulate.retrieval.data import NULL, RetrievalData, resample_time
from gesticulate.retrieval.inference import KeywordIndex
from gesticulate.text.frames import frame_word_vectors
from gesticulate.transcript.words import Word

PAIR_CHOICES = 4  # a clip pairs with one of the units of its type nearest it in length


@dataclass
class Batch:
    audio: NDArray[np.float32]  # (B, T, 44)
    text: NDArray[np.float32]  # (B, T, 384)
    sentence: NDArray[np.float32]  # (B, 384)
    keywords: NDArray[np.float32]  # (B, K) which types' keywords were said
    motion: NDArray[np.float32]  # (B, T, D); zeros for neutral clips
    valid: NDArray[np.bool_]  # (B, T) the clips' frames
    units: NDArray[np.int64]  # -1 for neutral clips
    types: NDArray[np.int64]  # len(types) for neutral clips
    # Where speech frames are read in context (``AugmentConfig.p_context``): the speech rows hold other clips'
    # speech around each clip, which starts at ``offset`` there; None: speech and motion share their frames.
    offset: NDArray[np.int64] | None = None
    speech_valid: NDArray[np.bool_] | None = None  # (B, T') the speech rows' frames, with their context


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


def pair_unit(data: RetrievalData, item: int, rng: np.random.Generator | None) -> int:
    """A unit of the item's type near its length (the nearest one without ``rng``); -1 for neutral clips."""
    it = data.items[item]
    if it.type == NULL:
        return -1
    units = [u for u, t in enumerate(data.unit_types) if t == it.type]
    n = len(data.audio[item])
    near = sorted(units, key=lambda u: (abs(np.log(len(data.motion[u]) / n)), u))[:PAIR_CHOICES]
    return near[0] if rng is None else near[int(rng.integers(len(near)))]


def sample(
    data: RetrievalData, item: int, unit: int, stats: MotionStats, keywords: KeywordIndex, rng: np.random.Generator | None,
    aug: AugmentConfig | None, crop: int | None, audio: NDArray | None = None, words: list[Word] | None = None,
    word_vecs: NDArray | None = None, sentence: NDArray | None = None, motions: list[NDArray] | None = None,
    context: tuple[int, int] | None = None,
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray, int]:
    """(audio, text frames, sentence embedding, keyword hits, motion, offset) of one clip paired with ``unit``
    (-1: none; the motion is then zeros); augmented when ``rng`` is given. ``motions``: the units' motions with
    ``stats`` already applied (training computes them once). ``context``: items whose speech (at most
    ``aug.context_s`` of each, at its own length) is said before and after the clip; the audio and text then
    cover all three and the clip's frames start at ``offset`` (0 without context)."""
    a = (data.audio[item] if audio is None else audio).astype(np.float32)
    ws = data.words[item] if words is None else words
    vecs = data.word_vecs[data.sentence_of[item]] if word_vecs is None else word_vecs
    sent = np.asarray(data.sent_emb[data.sentence_of[item]] if sentence is None else sentence, np.float32)
    if unit >= 0:  # the speech stretched to its unit's length, as the library times speech to motion
        m = motions[unit] if motions is not None else stats.apply(data.motion[unit])
        scale = len(m) / len(a)
        a = resample_time(a, len(m))
        ws = [Word(w.text, w.start * scale, w.end * scale) for w in ws]
    else:
        m = np.zeros((len(a), len(stats.mean) if stats.basis is None else stats.basis.shape[1]), np.float32)
    n = len(a)
    keep = np.ones(len(ws), bool)
    if rng is not None and aug is not None:
        if rng.random() < aug.p_speed:
            factor = float(rng.uniform(*aug.speed))
            idx = stretch_index(n, factor)
            a, m = take(a, idx), take(m, idx)
            ws = [Word(w.text, w.start / factor, w.end / factor) for w in ws]
        a = augment_speech(a, aug, rng)
        if len(vecs):
            rms = np.sqrt((vecs**2).mean(1, keepdims=True))
            vecs = vecs + aug.word_noise * rms * rng.normal(size=vecs.shape).astype(np.float32)
            keep = rng.random(len(vecs)) >= aug.word_drop
            vecs = vecs * keep[:, None]
    said = [w for w, k in zip(ws, keep, strict=False) if k]
    if crop is not None and len(a) > crop:
        s = int(rng.integers(0, len(a) - crop + 1)) if rng is not None else (len(a) - crop) // 2
        a, m = a[s : s + crop], m[s : s + crop]
        ws = [Word(w.text, w.start - s / FPS, w.end - s / FPS) for w in ws]
    offset = 0
    if context is not None and aug is not None:
        a, ws, vecs, extra, offset = _in_context(data, a, ws, vecs, context, int(aug.context_s * FPS))
        said += extra
    hits = keywords.hits([w.text for w in said])
    t = frame_word_vectors(ws, vecs, len(a), FPS) if len(vecs) else np.zeros((len(a), 384), np.float32)
    a = normalize(a)
    if rng is not None and aug is not None:
        sent = sent + rng.normal(0.0, aug.sentence_noise, sent.shape).astype(np.float32)
        sent = sent / max(float(np.linalg.norm(sent)), 1e-6)
    return a, t, sent, hits, m, offset


def _in_context(data: RetrievalData, a: NDArray, ws: list[Word], vecs: NDArray, context: tuple[int, int],
                most: int) -> tuple[NDArray, list[Word], NDArray, list[Word], int]:
    """The clip's features and words with the end of one clip's speech before them and the start of another's
    after (at most ``most`` frames each); returns them, the context's words and the clip's first frame."""
    before, after = context
    first = max(0, len(data.audio[before]) - most)  # the before clip's first kept frame
    pre = data.audio[before][first:].astype(np.float32)
    post = data.audio[after][:most].astype(np.float32)
    tail_at, post_at = len(pre) / FPS, (len(pre) + len(a)) / FPS

    def kept(j: int, shift: float, upto: float) -> tuple[list[Word], NDArray]:
        pairs = [(k, Word(w.text, w.start + shift, w.end + shift)) for k, w in enumerate(data.words[j])]
        pairs = [(k, w) for k, w in pairs if 0.0 <= w.start < upto]
        own = data.word_vecs[data.sentence_of[j]]
        return [w for _, w in pairs], own[[k for k, _ in pairs]].reshape(-1, own.shape[1]) if len(own) else own

    pre_words, pre_vecs = kept(before, -first / FPS, tail_at)
    post_words, post_vecs = kept(after, post_at, post_at + len(post) / FPS)
    clip = [Word(w.text, w.start + tail_at, w.end + tail_at) for w in ws]
    dims = vecs.shape[1] if len(vecs) else 384
    v = np.concatenate([x.reshape(-1, dims) for x in (pre_vecs, vecs, post_vecs)]).astype(np.float32)
    return np.concatenate([pre, a, post]), [*pre_words, *clip, *post_words], v, pre_words + post_words, len(pre)


def make_batch(
    data: RetrievalData, items: list[int], stats: MotionStats, keywords: KeywordIndex, rng: np.random.Generator | None,
    aug: AugmentConfig | None, crop: int | None, motions: list[NDArray] | None = None, units: list[int] | None = None,
    stretch: bool = True, context_pool: list[int] | None = None,
) -> Batch:
    """``stretch``: the speech stretched to its paired unit, with the unit's motion (frame level); else the speech
    at its own length and no motion (segment level: a shared length would tell a pair apart without meaning).
    ``context_pool``: clips whose speech may surround a stretched clip (``AugmentConfig.p_context``)."""
    units = [pair_unit(data, i, rng) for i in items] if units is None else units
    p_context = aug.p_context if aug is not None and stretch else 0.0
    parts = []
    for i, u in zip(items, units, strict=True):
        around = None
        if context_pool and rng is not None and rng.random() < p_context:
            around = (int(rng.choice(context_pool)), int(rng.choice(context_pool)))
        parts.append(sample(data, i, u if stretch else -1, stats, keywords, rng, aug, crop, motions=motions,
                            context=around))
    length = max(len(p[4]) for p in parts)
    valid = np.zeros((len(items), length), dtype=bool)
    for i, p in enumerate(parts):
        valid[i, : len(p[4])] = True
    offset, speech_valid = None, None
    speech_len = max(len(p[0]) for p in parts)
    if any(p[5] for p in parts) or speech_len != length:
        offset = np.array([p[5] for p in parts], dtype=np.int64)
        speech_valid = np.zeros((len(items), speech_len), dtype=bool)
        for i, p in enumerate(parts):
            speech_valid[i, : len(p[0])] = True
    return Batch(
        audio=pad([p[0] for p in parts], speech_len), text=pad([p[1] for p in parts], speech_len),
        sentence=np.stack([p[2] for p in parts]), keywords=np.stack([p[3] for p in parts]),
        motion=pad([p[4] for p in parts], length), valid=valid, units=np.array(units, dtype=np.int64),
        types=np.array([data.label(i) for i in items], dtype=np.int64), offset=offset, speech_valid=speech_valid,
    )


def type_batches(data: RetrievalData, items: list[int], batch: int, rng: np.random.Generator) -> list[list[int]]:
    """One epoch of batches in which no type appears twice: their units are each other's negatives (eq. 2),
    and two clips of one type would pair with units of one type. Lengths are bucketed within random chunks."""
    order = rng.permutation(items).tolist()
    chunk = 12 * batch
    batches: list[list[int]] = []
    for c in range(0, len(order), chunk):
        pending = sorted(order[c : c + chunk], key=lambda i: len(data.audio[i]))
        while pending:
            seen: set[str] = set()
            cur: list[int] = []
            rest: list[int] = []
            for i in pending:
                t = data.items[i].type
                if t in seen or len(cur) >= batch:
                    rest.append(i)
                else:
                    seen.add(t)
                    cur.append(i)
            if len(cur) < 2:
                break
            batches.append(cur)
            pending = rest
    return [batches[k] for k in rng.permutation(len(batches))]
