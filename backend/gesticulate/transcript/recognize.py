"""Speech recognition with pocketsphinx (model inside its wheel): words and their times.

The audio is cut into speech chunks at pauses (`vad.plan_chunks`), silence is never decoded, and
the chunks are decoded across processes. Each chunk is decoded as its own utterance from a reset
front end, so a word's result depends only on its chunk: the output is the same for any number of
workers.
"""

from __future__ import annotations

import contextlib
import json
import os
import pickle
import re
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from pocketsphinx import Decoder

from gesticulate.audio.decode import DEFAULT_SAMPLE_RATE, resample
from gesticulate.transcript.recognizer import ENGLISH, Recognizer, Transcription
from gesticulate.transcript.vad import Chunk, VadConfig, plan_chunks
from gesticulate.transcript.words import Word, normalize_word

_ALTERNATE = re.compile(r"\(\d+\)$")  # "to(3)": the third pronunciation of "to"


@dataclass(frozen=True)
class RecognizerConfig:
    # None: min(4, CPUs). More rarely pays: each worker loads its own model (~0.7 s) and a minute
    # of speech makes only about four 15 s chunks. 1 decodes in this process.
    workers: int | None = None
    vad: VadConfig = field(default_factory=VadConfig)
    # pocketsphinx options; None keeps its default. Measured on real speech (docs/ASR.md): topn=2
    # saves ~20% CPU for ~+0.03 WER, fwdflat=False saves less and costs more; so defaults.
    topn: int | None = None
    fwdflat: bool | None = None
    beam: float | None = None
    wbeam: float | None = None
    hmm: str | None = None  # acoustic model folder; None: the one inside the pocketsphinx wheel
    lm: str | None = None
    dictionary: str | None = None  # pocketsphinx's "dict" option

    def decoder_options(self) -> dict[str, object]:
        options: dict[str, object] = {"topn": self.topn, "fwdflat": self.fwdflat, "beam": self.beam, "wbeam": self.wbeam}
        options |= {"hmm": self.hmm, "lm": self.lm, "dict": self.dictionary}
        return {k: v for k, v in options.items() if v is not None}

    def worker_count(self) -> int:
        return self.workers if self.workers is not None else max(1, min(4, os.cpu_count() or 1))


def make_decoder(options: dict[str, object] | None = None, loglevel: str = "ERROR") -> Decoder:
    return Decoder(loglevel=loglevel, **(options or {}))


def to_pcm16(samples: np.ndarray) -> bytes:
    return (np.clip(samples, -1.0, 1.0) * 32767.0).astype("<i2").tobytes()


def is_filler(token: str) -> bool:
    """Silences and noises pocketsphinx reports as words: <s>, </s>, <sil>, [NOISE], +BREATH+."""
    return token.startswith(("<", "[", "+")) or not token


def segment_words(decoder: Decoder, offset_s: float = 0.0) -> list[Word]:
    """The words of the decoder's last utterance, fillers dropped, alternate-pronunciation marks removed."""
    frate = float(decoder.config["frate"])
    words = []
    for seg in decoder.seg() or []:  # None when the search found no result
        if is_filler(seg.word):
            continue
        # end_frame is the last frame of the word, inclusive.
        start, end = offset_s + seg.start_frame / frate, offset_s + (seg.end_frame + 1) / frate
        words.append(Word(_ALTERNATE.sub("", seg.word), start, end))
    return words


def decode_utterance(decoder: Decoder, pcm: bytes, offset_s: float = 0.0, fresh: bool = True) -> list[Word]:
    """Decode 16 kHz int16 PCM as one utterance (cepstral mean over the whole of it).

    pocketsphinx's front end carries its noise estimate from one utterance to the next; `fresh`
    resets it, so a chunk's words do not depend on which chunks the same decoder saw before.
    """
    if fresh:
        decoder.reinit_feat()
    decoder.start_utt()
    decoder.process_raw(pcm, full_utt=True)
    decoder.end_utt()
    return segment_words(decoder, offset_s)


def recognize(samples: np.ndarray, rate: int, config: RecognizerConfig = RecognizerConfig()) -> list[Word]:
    """Words with start/end seconds for float mono speech at any rate (resampled to 16 kHz)."""
    x = resample(samples, rate, DEFAULT_SAMPLE_RATE) if rate != DEFAULT_SAMPLE_RATE else np.asarray(samples, np.float32)
    chunks = plan_chunks(x, DEFAULT_SAMPLE_RATE, config.vad)
    if not chunks:
        return []
    jobs = [(c.start / DEFAULT_SAMPLE_RATE, to_pcm16(x[c.start : c.end])) for c in chunks]
    groups = partition(chunks, config.worker_count())
    options = config.decoder_options()
    if len(groups) == 1:
        results = [decode_jobs(make_decoder(options), jobs)]
    else:
        results = _decode_in_workers(options, [[jobs[i] for i in group] for group in groups])
    by_chunk: dict[int, list[Word]] = {}
    for group, words_per_chunk in zip(groups, results, strict=True):
        by_chunk.update(zip(group, words_per_chunk, strict=True))
    return [w for i in range(len(chunks)) for w in by_chunk[i]]


class PocketsphinxRecognizer(Recognizer):
    """The fallback engine: its English model is inside its wheel, no model folder needed; it cannot tell languages."""

    engine = "pocketsphinx"

    def __init__(self, config: RecognizerConfig = RecognizerConfig()) -> None:
        self.config = config

    def transcribe(self, samples: np.ndarray, rate: int, context: Sequence[Word] = ()) -> Transcription:
        words = [Word(normalize_word(w.text), w.start, w.end) for w in recognize(samples, rate, self.config)]
        words = [w for w in words if w.text]
        return Transcription(words, ENGLISH if words else None, None, self.engine)


def partition(chunks: Sequence[Chunk], workers: int) -> list[list[int]]:
    """Chunk indices split into at most `workers` groups of about equal audio length (longest first, deterministic)."""
    workers = max(1, min(workers, len(chunks)))
    loads = [0] * workers
    groups: list[list[int]] = [[] for _ in range(workers)]
    for i in sorted(range(len(chunks)), key=lambda i: (-(chunks[i].end - chunks[i].start), i)):
        w = loads.index(min(loads))
        groups[w].append(i)
        loads[w] += chunks[i].end - chunks[i].start
    return [sorted(g) for g in groups if g]


Job = tuple[float, bytes]  # (offset in seconds, 16 kHz int16 PCM)


def decode_jobs(decoder: Decoder, jobs: list[Job]) -> list[list[Word]]:
    return [decode_utterance(decoder, pcm, offset) for offset, pcm in jobs]


def _decode_in_workers(options: dict[str, object], groups: list[list[Job]]) -> list[list[list[Word]]]:
    """Each group in its own `python -m gesticulate.transcript.worker` process, all at once.

    Plain subprocesses rather than multiprocessing: fork is unsafe in a threaded server, and spawn
    re-imports the caller's __main__ (it breaks scripts without a main guard, and notebooks).
    Options go as JSON on argv, the chunks as a pickle on stdin, the words come back pickled on stdout.
    """
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    command = [sys.executable, "-m", "gesticulate.transcript.worker", json.dumps(options)]
    with contextlib.ExitStack() as stack:
        # stderr to files: a chatty worker can then never block on a full pipe while we read another.
        logs = [stack.enter_context(tempfile.TemporaryFile()) for _ in groups]
        procs = [
            stack.enter_context(subprocess.Popen(command, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=log))
            for log in logs
        ]
        stack.callback(_kill_all, procs)  # runs first on the way out: a worker left running after an error is ended
        for proc, group in zip(procs, groups, strict=True):
            assert proc.stdin is not None
            with contextlib.suppress(BrokenPipeError):  # a worker that died at start: its exit status says why, below
                proc.stdin.write(pickle.dumps(group))
                proc.stdin.close()
        outputs = []
        for proc, log in zip(procs, logs, strict=True):
            assert proc.stdout is not None
            out = proc.stdout.read()
            if proc.wait() != 0:
                log.seek(0)
                message = log.read().decode(errors="replace")[-2000:]
                raise RuntimeError(f"recognition worker failed ({proc.returncode}): {message}")
            outputs.append(pickle.loads(out))
        return outputs


def _kill_all(procs: list[subprocess.Popen[bytes]]) -> None:
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
