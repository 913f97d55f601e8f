"""Forced alignment: the caller's own text, timed against the audio by pocketsphinx.

Words missing from pocketsphinx's dictionary are left out of the alignment and get times
interpolated between their aligned neighbours. When the text cannot be aligned at all (it does
not match the audio), the words are spread over the detected speech in proportion to their
length, so the caller always gets one timed word per word of its text.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gesticulate.audio.decode import DEFAULT_SAMPLE_RATE, resample
from gesticulate.transcript.recognize import make_decoder, segment_words, to_pcm16
from gesticulate.transcript.vad import VadConfig, plan_chunks
from gesticulate.transcript.words import Word, normalize_text


@dataclass(frozen=True)
class AlignConfig:
    vad: VadConfig = field(default_factory=VadConfig)
    # Far wider than pocketsphinx's defaults (1e-48): the search is one path through the text, so a
    # wide beam costs little (64 s of speech: 2.8 s vs 2.6 s), and at the default beams unusual
    # voices (espeak-ng) lose the path and fail to align at all.
    beam: float = 1e-100
    wbeam: float = 1e-80
    hmm: str | None = None
    dictionary: str | None = None  # pocketsphinx's "dict" option

    def decoder_options(self) -> dict[str, object]:
        options: dict[str, object] = {"beam": self.beam, "pbeam": self.beam, "wbeam": self.wbeam}
        return options | {k: v for k, v in {"hmm": self.hmm, "dict": self.dictionary}.items() if v is not None}


def align(samples: np.ndarray, rate: int, text: str, config: AlignConfig = AlignConfig()) -> list[Word]:
    """One Word per normalised word of `text` (lower case, no punctuation), in order, with its time."""
    tokens = normalize_text(text)
    if not tokens:
        return []
    x = resample(samples, rate, DEFAULT_SAMPLE_RATE) if rate != DEFAULT_SAMPLE_RATE else np.asarray(samples, np.float32)
    duration = len(x) / DEFAULT_SAMPLE_RATE
    decoder = make_decoder(config.decoder_options(), loglevel="FATAL")  # a failed alignment is handled, not logged
    known = [i for i, t in enumerate(tokens) if decoder.lookup_word(t) is not None]
    timed: dict[int, Word] = {}
    if known:
        try:
            decoder.set_align_text(" ".join(tokens[i] for i in known))
            decoder.start_utt()
            decoder.process_raw(to_pcm16(x), full_utt=True)
            decoder.end_utt()
            aligned = segment_words(decoder)
        except RuntimeError:  # pocketsphinx raises when the text is unusable for it
            aligned = []
        # No path through the text (it does not match the audio) gives no words, or too few.
        if len(aligned) == len(known):
            timed = {i: Word(tokens[i], w.start, w.end) for i, w in zip(known, aligned, strict=True)}
    if not timed:
        return _spread(tokens, x, config.vad, duration)
    return _interpolate(tokens, timed, duration)


def _interpolate(tokens: list[str], timed: dict[int, Word], duration: float) -> list[Word]:
    """Times for the words pocketsphinx could not align: the gap between aligned neighbours, shared by length."""
    out: list[Word] = []
    i = 0
    while i < len(tokens):
        if i in timed:
            out.append(timed[i])
            i += 1
            continue
        j = i
        while j < len(tokens) and j not in timed:
            j += 1
        start = out[-1].end if out else 0.0
        end = timed[j].start if j < len(tokens) else duration
        if end <= start:  # no gap: take a share of the neighbours' time instead of inventing a negative span
            start = out[-1].start if out else 0.0
            end = timed[j].end if j < len(tokens) else duration
        out.extend(_share(tokens[i:j], start, end))
        i = j
    return out


def _spread(tokens: list[str], x: np.ndarray, vad: VadConfig, duration: float) -> list[Word]:
    chunks = plan_chunks(x, DEFAULT_SAMPLE_RATE, vad)
    spans = [c.seconds(DEFAULT_SAMPLE_RATE) for c in chunks] or [(0.0, duration)]
    # Lay the speech spans end to end, share that time by word length, then map back into the spans.
    lengths = np.array([b - a for a, b in spans])
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    shared = _share(tokens, 0.0, float(cumulative[-1]))

    def to_audio_time(t: float) -> float:
        k = int(np.clip(np.searchsorted(cumulative, t, side="right") - 1, 0, len(spans) - 1))
        return float(spans[k][0] + min(t - cumulative[k], lengths[k]))

    return [Word(w.text, to_audio_time(w.start), to_audio_time(w.end)) for w in shared]


def _share(tokens: list[str], start: float, end: float) -> list[Word]:
    weights = np.array([len(t) + 1 for t in tokens], dtype=float)
    edges = start + (end - start) * np.concatenate([[0.0], np.cumsum(weights)]) / weights.sum()
    return [Word(t, float(a), float(b)) for t, a, b in zip(tokens, edges[:-1], edges[1:], strict=True)]
