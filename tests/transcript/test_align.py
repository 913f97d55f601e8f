from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from gesticulate.audio.decode import decode_audio
from gesticulate.transcript.align import align
from gesticulate.transcript.evaluate import score_words
from gesticulate.transcript.textgrid import read_textgrid
from gesticulate.transcript.words import Word, normalize_text
from tests.transcript.speech import RATE, Speech, inside


def ordered(words: list[Word], duration: float) -> bool:
    return all(0 <= w.start <= w.end <= duration + 1e-6 for w in words) and all(
        a.end <= b.start + 1e-6 for a, b in itertools.pairwise(words)
    )


def test_phrases_land_where_they_were_spoken(speech: Speech) -> None:
    words = align(speech.samples, RATE, "The weather is NICE today! I would like a cup of coffee. Please, open the door.")
    assert [w.text for w in words] == normalize_text(speech.text)
    assert ordered(words, len(speech.samples) / RATE)
    k = 0
    for phrase, (a, b) in zip(speech.phrases, speech.spans, strict=True):
        n = len(phrase.split())
        first, last = words[k], words[k + n - 1]
        assert abs(first.start - a) < 0.1 and abs(last.end - b) < 0.15, phrase
        k += n


def test_unknown_words_are_interpolated(speech: Speech) -> None:
    text = "the weather is zorblax today i would like a cup of coffee please open the door"
    words = align(speech.samples, RATE, text)
    assert [w.text for w in words] == text.split()
    assert ordered(words, len(speech.samples) / RATE)
    i = text.split().index("zorblax")
    assert words[i - 1].end <= words[i].start < words[i].end <= words[i + 1].start
    assert inside(words[i], speech.spans[:1], slack=0.1)  # it sits in the first phrase, where "nice" was said


@pytest.mark.parametrize(
    "text",
    ["completely different words about elephants and mathematics", "zorblax quuxnorf", "hello"],
    ids=["other-text", "all-unknown", "one-word"],
)
def test_text_that_does_not_match_still_gives_ordered_words(speech: Speech, text: str) -> None:
    words = align(speech.samples, RATE, text)
    assert [w.text for w in words] == text.split()
    assert ordered(words, len(speech.samples) / RATE)
    # Spread over the speech (or aligned somewhere in it), never in the leading silence.
    assert words[0].start >= speech.spans[0][0] - 0.3


def test_empty_text_and_silence() -> None:
    assert align(np.zeros(RATE, np.float32), RATE, "  ,. ") == []
    words = align(np.zeros(RATE, np.float32), RATE, "hello there")
    assert [w.text for w in words] == ["hello", "there"] and ordered(words, 1.0)


def test_real_speech_with_its_true_text(data_root: Path) -> None:
    wav, grid = data_root / "beat2" / "2_scott_0_1_1.wav", data_root / "beat2" / "2_scott_0_1_1.TextGrid"
    if not wav.is_file():
        pytest.skip(f"{wav} not found")
    audio = decode_audio(wav)
    ref = read_textgrid(grid)
    words = align(audio.samples, audio.sample_rate, " ".join(w.text for w in ref))
    scores = score_words(ref, words)
    assert scores.wer == 0 and len(words) == len(ref)
    errors = scores.start_errors()
    assert np.median(errors) < 0.03 and errors.mean() < 0.06
