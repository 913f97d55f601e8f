"""Energy voice-activity detection and the deterministic split of speech into chunks at pauses.

The recogniser decodes only the chunks (silence costs nothing) and decodes them in parallel;
every cut lies in a pause, so no word is split between two chunks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class VadConfig:
    frame_s: float = 0.01
    # Speech is louder than both the noise floor + floor_margin_db and the loud level - range_db,
    # but the threshold stays at least min_headroom_db under the loud level: with no pause at all
    # the "floor" percentile is speech itself.
    floor_margin_db: float = 12.0
    range_db: float = 40.0
    min_headroom_db: float = 20.0
    min_floor_db: float = -70.0  # digital silence would otherwise put the floor at -100 dB
    min_speech_db: float = -60.0  # nothing quieter is speech, whatever the rest of the file
    min_pause_s: float = 0.3  # quieter stretches shorter than this stay inside a chunk
    min_speech_s: float = 0.08  # louder blips shorter than this are clicks, not speech
    pad_s: float = 0.25  # context kept each side of a chunk: word edges and breaths are soft
    # Neighbouring speech joins one chunk while it spans at most target_chunk_s and the pause
    # between is at most max_join_gap_s: pocketsphinx is markedly more accurate on 15 s utterances
    # than on 3 s ones (its language model and cepstral mean need context; docs/ASR.md).
    target_chunk_s: float = 15.0
    max_join_gap_s: float = 2.0
    max_chunk_s: float = 20.0  # longer stretches without a pause are cut at their quietest frame


@dataclass(frozen=True)
class Chunk:
    start: int  # sample index, inclusive
    end: int  # sample index, exclusive

    def seconds(self, rate: int) -> tuple[float, float]:
        return self.start / rate, self.end / rate


def frame_energy_db(samples: np.ndarray, rate: int, frame_s: float) -> np.ndarray:
    hop = max(1, round(frame_s * rate))
    n = len(samples) // hop
    if n == 0:
        return np.zeros(0)
    # Summed in place (einsum), without float64 copies of the whole take: those cost a streamed take's first
    # chunk 0.06 s of page faults on the first take after a start.
    frames = np.asarray(samples[: n * hop], dtype=np.float32).reshape(n, hop)
    power = np.einsum("ij,ij->i", frames, frames, dtype=np.float64) / hop
    return 10 * np.log10(power + 1e-12)


def speech_mask(samples: np.ndarray, rate: int, config: VadConfig = VadConfig()) -> np.ndarray:
    """One boolean per frame: speech after closing short pauses and dropping short blips."""
    db = frame_energy_db(samples, rate, config.frame_s)
    if len(db) == 0:
        return np.zeros(0, bool)
    floor = max(float(np.percentile(db, 10)), config.min_floor_db)
    loud = float(np.percentile(db, 99))
    threshold = min(max(floor + config.floor_margin_db, loud - config.range_db), loud - config.min_headroom_db)
    threshold = max(threshold, config.min_speech_db)
    mask = db > threshold
    mask = _fill_short_runs(mask, value=False, max_len=round(config.min_pause_s / config.frame_s))
    return _fill_short_runs(mask, value=True, max_len=round(config.min_speech_s / config.frame_s))


def plan_chunks(samples: np.ndarray, rate: int, config: VadConfig = VadConfig()) -> list[Chunk]:
    """Speech regions, padded, joined up to target_chunk_s, cut at pauses and at most max_chunk_s long.

    Only the samples decide (greedy, in time order): the same input gives the same chunks.
    """
    mask = speech_mask(samples, rate, config)
    hop = max(1, round(config.frame_s * rate))
    db = frame_energy_db(samples, rate, config.frame_s)
    pad = round(config.pad_s / config.frame_s)
    max_frames = max(1, round(config.max_chunk_s / config.frame_s))
    target, max_gap = round(config.target_chunk_s / config.frame_s), round(config.max_join_gap_s / config.frame_s)
    regions: list[tuple[int, int]] = []
    for start, end in _runs(mask):
        if regions and end - regions[-1][0] <= target and start - regions[-1][1] <= max_gap:
            regions[-1] = (regions[-1][0], end)
        else:
            regions.append((start, end))
    chunks: list[Chunk] = []
    for start, end in regions:
        a, b = max(0, start - pad), min(len(mask), end + pad)
        for s, e in _split_long(db, a, b, max_frames):
            chunks.append(Chunk(s * hop, min(len(samples), e * hop)))
    # Padding can make neighbours overlap: the boundary goes to the middle of the overlap.
    merged: list[Chunk] = []
    for c in chunks:
        if merged and c.start < merged[-1].end:
            mid = (c.start + merged[-1].end) // 2
            merged[-1] = Chunk(merged[-1].start, mid)
            c = Chunk(mid, c.end)
        merged.append(c)
    return merged


def cut_points(samples: np.ndarray, rate: int, config: VadConfig = VadConfig()) -> list[int]:
    """Sample indexes in the middle of every pause between speech (at least ``min_pause_s``): cuts that split no word."""
    mask = speech_mask(samples, rate, config)
    hop = max(1, round(config.frame_s * rate))
    return [(a + b) // 2 * hop for a, b in _runs(~mask) if a > 0 and b < len(mask)]


def quietest_sample(samples: np.ndarray, rate: int, lo: int, hi: int, config: VadConfig = VadConfig()) -> int:
    """The start of the quietest frame in samples ``lo .. hi``: where to cut speech that has no pause."""
    hop = max(1, round(config.frame_s * rate))
    a, b = lo // hop, max(lo // hop + 1, hi // hop)
    db = frame_energy_db(samples[a * hop : b * hop], rate, config.frame_s)
    return (a + int(np.argmin(db))) * hop if len(db) else lo


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _fill_short_runs(mask: np.ndarray, value: bool, max_len: int) -> np.ndarray:
    """Flip inner runs of `value` shorter than max_len (runs at the edges are kept when filling pauses)."""
    out = mask.copy()
    runs = _runs(mask == value)
    for a, b in runs:
        inner = a > 0 and b < len(mask)
        if b - a < max_len and (inner or value):
            out[a:b] = not value
    return out


def _split_long(db: np.ndarray, start: int, end: int, max_frames: int) -> list[tuple[int, int]]:
    pieces: list[tuple[int, int]] = []
    while end - start > max_frames:
        # The quietest frame in the second half of the allowed span: cuts land between words, not in them.
        lo, hi = start + max_frames // 2, start + max_frames
        cut = lo + int(np.argmin(db[lo:hi]))
        pieces.append((start, cut))
        start = cut
    pieces.append((start, end))
    return pieces
