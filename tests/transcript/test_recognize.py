from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from gesticulate.audio.decode import decode_audio
from gesticulate.transcript.evaluate import score_words
from gesticulate.transcript.recognize import RecognizerConfig, is_filler, partition, recognize
from gesticulate.transcript.textgrid import read_textgrid
from gesticulate.transcript.vad import Chunk, VadConfig, plan_chunks
from gesticulate.transcript.words import Word
from tests.transcript.speech import RATE, Speech, inside


def test_fillers() -> None:
    assert all(is_filler(t) for t in ["<s>", "</s>", "<sil>", "[NOISE]", "+BREATH+", ""])
    assert not any(is_filler(t) for t in ["hello", "i'll", "a"])


def test_partition_balances_and_is_deterministic() -> None:
    chunks = [Chunk(0, n) for n in [50, 10, 40, 30, 20, 60]]
    groups = partition(chunks, 2)
    assert sorted(itertools.chain(*groups)) == list(range(6))
    loads = [sum(chunks[i].end for i in g) for g in groups]
    assert abs(loads[0] - loads[1]) <= 10
    assert groups == partition(list(chunks), 2) and all(g == sorted(g) for g in groups)
    assert partition(chunks[:1], 4) == [[0]]


def test_words_are_the_same_for_any_number_of_workers(speech: Speech) -> None:
    vad = VadConfig(target_chunk_s=0)  # one chunk per phrase, so two workers really share them
    assert len(plan_chunks(speech.samples, RATE, vad)) == 3
    single = recognize(speech.samples, RATE, RecognizerConfig(workers=1, vad=vad))
    parallel = recognize(speech.samples, RATE, RecognizerConfig(workers=2, vad=vad))
    assert single == parallel
    assert len(single) >= 5
    assert not any(is_filler(w.text) or "(" in w.text for w in single)
    assert all(w.start < w.end for w in single) and all(a.end <= b.start for a, b in itertools.pairwise(single))
    # Times are in the input's clock (chunk offsets added), inside the phrases.
    assert all(inside(w, speech.spans, slack=0.3) for w in single)
    truth = [Word(t, a, b) for phrase, (a, b) in zip(speech.phrases, speech.spans, strict=True) for t in phrase.split()]
    assert score_words(truth, single).wer < 0.9  # espeak-ng is far from the model's voices: a loose bound


def test_silence_gives_no_words() -> None:
    assert recognize(np.zeros(RATE, np.float32), RATE) == []


def test_real_speech_excerpt(data_root: Path) -> None:
    wav, grid = data_root / "beat2" / "2_scott_0_1_1.wav", data_root / "beat2" / "2_scott_0_1_1.TextGrid"
    if not wav.is_file():
        pytest.skip(f"{wav} not found")
    # 20 s, cut in a pause; at 48 kHz to go through the resampling path too.
    audio = decode_audio(wav, sample_rate=48000)
    start, end = 1.2, 21.3
    hyp = recognize(audio.samples[round(start * 48000) : round(end * 48000)], 48000, RecognizerConfig(workers=2))
    ref = [w for w in read_textgrid(grid) if start <= w.start and w.end <= end]
    scores = score_words(ref, [Word(w.text, w.start + start, w.end + start) for w in hyp])
    assert scores.wer < 0.65  # pocketsphinx's generic model on conversational speech: about 0.5 (docs/ASR.md)
    assert np.median(scores.start_errors()) < 0.05


def test_a_failing_worker_is_reported(speech: Speech, tmp_path: Path) -> None:
    config = RecognizerConfig(workers=2, vad=VadConfig(target_chunk_s=0), hmm=str(tmp_path / "no-such-model"))
    with pytest.raises(RuntimeError, match="recognition worker failed"):
        recognize(speech.samples, RATE, config)
