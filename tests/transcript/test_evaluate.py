from __future__ import annotations

import numpy as np

from gesticulate.transcript.evaluate import score_words
from gesticulate.transcript.words import Word, normalize_text, normalize_word


def words(text: str, start: float = 0.0, step: float = 0.5) -> list[Word]:
    return [Word(t, start + i * step, start + i * step + 0.4) for i, t in enumerate(text.split())]


def test_normalisation() -> None:
    assert normalize_word("Hello,") == "hello"
    assert normalize_word("I\u2019ll") == "i'll"
    assert normalize_word("--") == ""
    assert normalize_text("Well -- I'll GO, then; ok?") == ["well", "i'll", "go", "then", "ok"]


def test_word_error_rate_counts() -> None:
    ref = words("the cat sat on the mat")
    assert score_words(ref, words("The cat, sat on the mat.")).wer == 0
    s = score_words(words("one two three four five six"), words("one too three five six seven"))
    assert (s.substitutions, s.deletions, s.insertions) == (1, 1, 1)
    assert s.wer == 3 / 6
    assert [r.text for r, _ in s.matched] == ["one", "three", "five", "six"]
    assert score_words(ref, []).wer == 1.0
    assert score_words([], words("extra")).insertions == 1


def test_start_errors_of_matched_words() -> None:
    ref = words("one two three four")
    hyp = [Word(w.text, w.start + d, w.end) for w, d in zip(ref, [0.1, -0.2, 0.0, 0.05], strict=True)]
    hyp[2] = Word("tree", hyp[2].start, hyp[2].end)  # a substitution: not matched, not timed
    errors = score_words(ref, hyp).start_errors()
    np.testing.assert_allclose(errors, [0.1, 0.2, 0.05])
