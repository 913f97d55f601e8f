"""Whisper through faster-whisper (CTranslate2, int8 on the CPU): the default recogniser.

- Silero VAD (an ONNX file inside faster-whisper's wheel) runs first and only the speech it
  finds is decoded: audio with none (silence, noise, tones) gives no words without Whisper
  running at all, where Whisper alone invents "you" or "Thank you.".
- The language is detected on the first window of speech (up to 30 s), from the encoder pass
  that the transcription needs anyway (`_EncoderReuse` hands it over); when that short pass
  does not rank English first, again on the whole window.
  English unless another language is at least `min_language_probability` likely.
- A beam of 3 by default (`beam_size`; 1 is greedy), one temperature fallback; a window
  whose result still fails the compression-ratio (repetition loops, as on babble) or mean
  log-probability threshold (a stricter one where Whisper itself doubts there is speech) is
  dropped, not kept as faster-whisper would. A window saying only one of Whisper's stock phrases
  ("Thank you.", "Thanks for watching!": what its subtitle training data ends on) is dropped on
  milder doubt: on babble a beam of 3 ends with "Thank you very much." that passes both checks,
  and the stock phrases are most of what Whisper invents over non-speech (Barański et al. 2025,
  "bag of hallucinations"). No conditioning on the
  previous window's text (it carries a loop on); a streamed chunk gets the words known before
  it as its prompt instead.
- The encoder reads a window's speech and `encoder_tail_frames` after it (at least
  `encoder_min_frames`), not the whole 30 s window padded with silence: CTranslate2 takes any
  length, and its cost grows faster than it. A 5 s chunk (a streamed take's first) is heard in
  0.3-0.4 s instead of 1.4 s. The tail keeps the accuracy: with 1 s the last window of a take
  lost words, with 5 s some words' times slipped into the sentence before; with 3 s the WERs and
  the word times are the full window's within a few words (docs/ASR.md).
- Whisper's word times come from its cross-attention, which gives a pause to the word after it
  ("i" of "... today. I would" began 1.1 s early, on one CPU and not another); each word is cut
  to the speech the energy VAD hears inside it (pauses of 0.3 s or more), so the gesture placed
  on a word's one-third point lands on the word, not in the pause before it.
- CTranslate2 releases the GIL while it decodes, so recognition runs in the caller's thread:
  unlike pocketsphinx, no worker processes.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from gesticulate.audio.decode import DEFAULT_SAMPLE_RATE, resample
from gesticulate.transcript.asr_model import DEFAULT_MODEL_DIR, FALLBACK_HINT, AsrModelError, check_folder, verify_packaged
from gesticulate.transcript.recognizer import ENGLISH, Recognizer, Transcription
from gesticulate.transcript.vad import VadConfig, speech_mask
from gesticulate.transcript.words import Word, normalize_text

WINDOW_FRAMES = 3000  # Whisper's 30 s window, in 10 ms mel frames
VAD = VadConfig()  # the energy VAD whose speech frames the word times are cut to
# What Whisper says over non-speech, normalised; a window of only these is held to the stock-phrase checks.
STOCK_PHRASES = frozenset({
    "thank you", "thank you very much", "thank you so much", "thanks", "thanks for watching",
    "thank you for watching", "thanks for listening", "thank you for listening", "please subscribe",
    "subscribe", "bye", "bye bye", "you", "so", "okay", "oh",
})


@dataclass(frozen=True)
class WhisperConfig:
    model_dir: Path | None = None  # None: the assembled Whisper base, checked against its published hash
    # One: its decoding is sequential (64 s of speech: 5.44 s on one thread, 5.84 s on two, idle 2-core
    # machine), and in a streamed take the other core draws motion meanwhile.
    threads: int = 1
    compute_type: str = "int8"  # CTranslate2's fastest on a CPU; "float32" for a model without int8 support
    # A beam of 3: on the BEAT2 take WER 0.095 (greedy 0.106), on espeak-ng's Scottish voice 0.094 (greedy
    # 0.110), for ~15 % more CPU than greedy; 5 gains little more for another ~10 % (docs/ASR.md). 1: greedy.
    beam_size: int = 3
    language: str | None = None  # None: detect
    min_language_probability: float = 0.5  # another language only when at least this likely
    temperatures: tuple[float, ...] = (0.0, 0.5)  # the first, then one fallback for a failed window
    compression_ratio_threshold: float = 2.4  # gzip ratio of a window's text: higher is a repetition loop
    log_prob_threshold: float = -1.0  # mean token log-probability of a window: lower is a guess
    no_speech_threshold: float = 0.6
    # A window whose no-speech probability is over that threshold is kept only when decoded at least this
    # confidently (Whisper's own rule asks log_prob_threshold). Beam search raises log-probabilities: on
    # 60 s of babble a beam of 3 ends with "Thank you very much." at no-speech 0.78 and -0.90; real speech
    # measured no-speech <= 0.37 and >= -0.33 (the BEAT2 take, 40 espeak-ng sentences).
    doubtful_log_prob_threshold: float = -0.5
    # A window of stock phrases only (STOCK_PHRASES) is dropped when its no-speech probability is over this: the babble's
    # "Thank you very much." came at 0.56 (log-probability -0.92, passing both checks above) with today's packages;
    # spoken stock phrases at <= 0.09. Not their log-probability: a short phrase is decoded at about -0.75 when spoken.
    stock_no_speech_threshold: float = 0.3
    # Word times cut to the energy VAD's speech (see the header); False: Whisper's own, the baseline of bench_asr.py.
    trim_words_to_speech: bool = True
    vad_threshold: float = 0.5  # Silero speech probability
    vad_min_silence_ms: int = 2000  # shorter pauses stay inside a speech chunk (Whisper wants context)
    vad_pad_ms: int = 400
    prompt_words: int = 40  # known words given as the prompt of a streamed chunk
    encoder_tail_frames: int = 300  # padding the encoder reads after a window's speech (10 ms frames)
    # The least it reads: with no minimum, 110 one-sentence takes lost words (Scottish voice: WER 0.202 against 0.171).
    encoder_min_frames: int = 1000


def unpadded_frames(window: np.ndarray) -> int:
    """Mel frames before a window's padding. faster-whisper pads a take's last window with zeros after normalisation:
    log10 power -4 in every bin at once, which no audio frame has (a whole window's floor lies 8 under its loudest)."""
    frames = window.reshape(-1, window.shape[-1])
    heard = np.flatnonzero(np.any(frames != 0, axis=0))
    return int(heard[-1]) + 1 if len(heard) else 0


class _ShortEncoder:
    """Stands in for the model's `encode`: a window cut to its speech and a tail of padding (see the header)."""

    def __init__(self, encode: Callable[[np.ndarray], Any], tail_frames: int, min_frames: int) -> None:
        self._encode = encode
        self.tail_frames, self.min_frames = tail_frames, min_frames

    def __call__(self, window: np.ndarray) -> Any:
        keep = min(window.shape[-1], max(unpadded_frames(window) + self.tail_frames, self.min_frames))
        keep += keep % 2  # the encoder's convolutions halve the frames
        return self._encode(np.ascontiguousarray(window[..., :keep]))


class _EncoderReuse:
    """Stands in for the model's `encode`: the output for features it was primed with is handed back.

    Compared by content, so a hit is always right, and a concurrent take that primes in between
    only costs a recomputation.
    """

    def __init__(self, encode: Callable[[np.ndarray], Any]) -> None:
        self._encode = encode
        self._primed: tuple[np.ndarray, Any] | None = None

    def prime(self, features: np.ndarray, encode: Callable[[np.ndarray], Any] | None = None) -> Any:
        output = (encode or self._encode)(features)
        self._primed = (features, output)
        return output

    def __call__(self, features: np.ndarray) -> Any:
        primed = self._primed
        if primed is not None and primed[0].shape == features.shape and np.array_equal(primed[0], features):
            self._primed = None
            return primed[1]
        return self._encode(features)


class WhisperRecognizer(Recognizer):
    engine = "whisper"

    def __init__(self, config: WhisperConfig = WhisperConfig()) -> None:
        folder = config.model_dir or DEFAULT_MODEL_DIR
        if config.model_dir is None:
            verify_packaged(folder)
        else:
            check_folder(folder)
        from faster_whisper import WhisperModel  # imported here: ~0.3 s that only recognition needs

        try:
            self._model = WhisperModel(str(folder), device="cpu", compute_type=config.compute_type,
                                       cpu_threads=config.threads, local_files_only=True)
        except (RuntimeError, ValueError, OSError) as err:  # CTranslate2's message for a damaged or foreign model.bin
            raise AsrModelError(f"cannot load the Whisper model in {folder} ({err}): {FALLBACK_HINT}") from err
        self._whole_encode = self._model.encode
        short = _ShortEncoder(self._whole_encode, config.encoder_tail_frames, config.encoder_min_frames)
        self._reuse = _EncoderReuse(short)
        self._model.encode = self._reuse  # faster-whisper calls self.encode for every window
        self.config = config
        self.model_dir = folder

    def configured(self, **changes: Any) -> WhisperRecognizer:
        """The same loaded model with other decoding settings (a beam, a fixed language): nothing is reloaded."""
        config = replace(self.config, **changes)
        loaded = ("model_dir", "threads", "compute_type", "encoder_tail_frames", "encoder_min_frames")
        if any(getattr(config, k) != getattr(self.config, k) for k in loaded):
            raise ValueError(f"{', '.join(loaded)} are fixed when the model loads: make another WhisperRecognizer")
        other = copy.copy(self)
        other.config = config
        return other

    @property
    def multilingual(self) -> bool:
        return bool(self._model.model.is_multilingual)

    def transcribe(self, samples: np.ndarray, rate: int, context: Sequence[Word] = ()) -> Transcription:
        from faster_whisper.vad import VadOptions, get_speech_timestamps

        cfg = self.config
        x = resample(samples, rate, DEFAULT_SAMPLE_RATE) if rate != DEFAULT_SAMPLE_RATE else samples
        x = np.ascontiguousarray(x, dtype=np.float32)
        vad = VadOptions(threshold=cfg.vad_threshold, min_silence_duration_ms=cfg.vad_min_silence_ms,
                         speech_pad_ms=cfg.vad_pad_ms)
        spans = [(int(c["start"]), int(c["end"])) for c in get_speech_timestamps(x, vad, DEFAULT_SAMPLE_RATE)]
        if not spans:
            return Transcription([], None, None, self.engine)
        speech = np.concatenate([x[a:b] for a, b in spans])
        language, probability = self._language(speech)
        prompt = " ".join(w.text for w in context[-cfg.prompt_words:]) if cfg.prompt_words else ""
        segments, _ = self._model.transcribe(
            speech, language=language, task="transcribe", beam_size=cfg.beam_size, temperature=list(cfg.temperatures),
            compression_ratio_threshold=cfg.compression_ratio_threshold, log_prob_threshold=cfg.log_prob_threshold,
            no_speech_threshold=cfg.no_speech_threshold, condition_on_previous_text=False,
            initial_prompt=prompt or None, word_timestamps=True, vad_filter=False,
        )
        clock = _SpeechClock(spans)
        words: list[Word] = []
        for segment in segments:  # a generator: decoding happens as it is read
            if segment.compression_ratio > cfg.compression_ratio_threshold or segment.avg_logprob < cfg.log_prob_threshold:
                continue
            if segment.no_speech_prob > cfg.no_speech_threshold and segment.avg_logprob < cfg.doubtful_log_prob_threshold:
                continue
            if segment.no_speech_prob > cfg.stock_no_speech_threshold and is_stock_phrase(segment.text):
                continue
            for w in segment.words or []:
                words += split_word(w.word, *clock.original(w.start, w.end))
        if cfg.trim_words_to_speech:
            words = trim_to_speech(words, speech_mask(x, DEFAULT_SAMPLE_RATE, VAD), VAD.frame_s)
        return Transcription(tidy(words, len(x) / DEFAULT_SAMPLE_RATE), language, probability, self.engine)

    def _language(self, speech: np.ndarray) -> tuple[str, float | None]:
        """The configured language, or the one the first window's encoding says (that encoding kept for decoding)."""
        if self.config.language:
            return self.config.language, None
        if not self.multilingual:
            return ENGLISH, None
        from faster_whisper.audio import pad_or_trim

        # The first window exactly as faster-whisper's transcribe cuts it, so the reuse hits.
        features = self._model.feature_extractor(speech)
        first = pad_or_trim(features[:, : min(WINDOW_FRAMES, features.shape[-1] - 1)])
        ranked = self._ranked_languages(self._reuse.prime(first))
        if ranked[0][0] != ENGLISH:
            # Another language is judged on the whole window, as Whisper was trained: on the shorter encoding 2 in
            # 100 espeak-ng English sentences came out Dutch or Latin (then dropped as guesses), and a German one
            # too doubtful to count (0.30 against 0.67). The decoding then reads that whole encoding too.
            ranked = self._ranked_languages(self._reuse.prime(first, encode=self._whole_encode))
        best, p_best = ranked[0]
        if best != ENGLISH and p_best >= self.config.min_language_probability:
            return best, p_best
        return ENGLISH, dict(ranked).get(ENGLISH, 0.0)

    def _ranked_languages(self, encoded: Any) -> list[tuple[str, float]]:
        return [(token[2:-2], float(p)) for token, p in self._model.model.detect_language(encoded)[0]]


class _SpeechClock:
    """From the time in the concatenated speech chunks back to the time in the audio."""

    def __init__(self, spans: list[tuple[int, int]]) -> None:
        lengths = np.array([b - a for a, b in spans], dtype=np.int64)
        self.starts = np.array([a for a, _ in spans], dtype=np.int64)
        self.offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])  # where each chunk begins in the speech
        self.ends = self.offsets + lengths

    def original(self, start: float, end: float) -> tuple[float, float]:
        # One chunk for both ends, the one holding the middle: a word never straddles a removed silence.
        middle = (start + end) / 2 * DEFAULT_SAMPLE_RATE
        i = min(int(np.searchsorted(self.ends, middle, side="right")), len(self.ends) - 1)
        shift = (self.starts[i] - self.offsets[i]) / DEFAULT_SAMPLE_RATE
        return start + shift, end + shift


def is_stock_phrase(text: str) -> bool:
    """Whether a window's text is only Whisper's stock phrases ("Thank you. Thank you.")."""
    sentences = [" ".join(normalize_text(part)) for part in re.split(r"[.!?]+", text)]
    said = [s for s in sentences if s]
    return bool(said) and all(s in STOCK_PHRASES for s in said)


def split_word(text: str, start: float, end: float) -> list[Word]:
    """Whisper's word (" Hello,", " well-known") as normalised words, its time shared by their length."""
    tokens = normalize_text(text)
    if len(tokens) <= 1:
        return [Word(t, start, end) for t in tokens]
    weights = np.cumsum([0] + [len(t) for t in tokens]) / sum(len(t) for t in tokens)
    edges = start + weights * (end - start)
    return [Word(t, float(a), float(b)) for t, a, b in zip(tokens, edges[:-1], edges[1:], strict=True)]


def trim_to_speech(words: list[Word], mask: np.ndarray, frame_s: float) -> list[Word]:
    """Each word cut to the speech inside it. A word reaching over a pause into the stretch of speech that its
    neighbour is heard in gives that stretch up to the neighbour; a word with no speech inside is left as it is."""
    runs = np.cumsum(np.diff(np.concatenate([[False], mask]).astype(np.int8)) == 1) * mask  # 0: no speech, k: k-th
    n = len(mask)

    def run_at(t: float) -> int:
        return int(runs[min(max(int(t / frame_s), 0), n - 1)]) if n else 0

    out: list[Word] = []
    for i, w in enumerate(words):
        a, b = min(int(w.start / frame_s), n), min(int(np.ceil(w.end / frame_s)), n)
        inside = runs[a:b]
        kept = [int(k) for k in np.unique(inside[inside > 0])]
        if len(kept) > 1 and i > 0 and kept[0] == run_at(words[i - 1].end - frame_s / 2):
            kept = kept[1:]
        if len(kept) > 1 and i + 1 < len(words) and kept[-1] == run_at(words[i + 1].start + frame_s / 2):
            kept = kept[:-1]
        heard = np.flatnonzero(np.isin(inside, kept)) if kept else np.zeros(0, np.int64)
        if len(heard) == 0:
            out.append(w)
            continue
        out.append(Word(w.text, max(w.start, (a + heard[0]) * frame_s), min(w.end, (a + heard[-1] + 1) * frame_s)))
    return out


def tidy(words: list[Word], duration: float) -> list[Word]:
    """Inside [0, duration], each word starting where or after the previous ends (window overlaps can disagree)."""
    out: list[Word] = []
    for w in sorted(words, key=lambda w: w.start):
        start = min(max(w.start, out[-1].end if out else 0.0), duration)
        out.append(Word(w.text, start, min(max(w.end, start), duration)))
    return out
