"""Word error rate through an edit-distance alignment, and the timing error of the words it matches."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gesticulate.transcript.words import Word, normalize_word


@dataclass(frozen=True)
class WordScores:
    reference_words: int
    substitutions: int
    deletions: int
    insertions: int
    matched: list[tuple[Word, Word]]  # (reference, hypothesis) pairs with the same normalised text

    @property
    def wer(self) -> float:
        return (self.substitutions + self.deletions + self.insertions) / max(1, self.reference_words)

    def start_errors(self) -> np.ndarray:
        """|start difference| in seconds for every matched word."""
        return np.array([abs(r.start - h.start) for r, h in self.matched], dtype=float)


def score_words(reference: Sequence[Word], hypothesis: Sequence[Word]) -> WordScores:
    """Levenshtein alignment of normalised words (lower case, no punctuation); empty ones are dropped."""
    ref = [w for w in reference if normalize_word(w.text)]
    hyp = [w for w in hypothesis if normalize_word(w.text)]
    r = [normalize_word(w.text) for w in ref]
    h = [normalize_word(w.text) for w in hyp]
    n, m = len(r), len(h)
    cost = np.zeros((n + 1, m + 1), dtype=np.int32)
    cost[:, 0] = np.arange(n + 1)
    cost[0, :] = np.arange(m + 1)
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            cost[i, j] = min(cost[i - 1, j] + 1, cost[i, j - 1] + 1, cost[i - 1, j - 1] + (r[i - 1] != h[j - 1]))
    subs = dels = ins = 0
    matched: list[tuple[Word, Word]] = []
    i, j = n, m
    while i > 0 or j > 0:  # backtrace, preferring the diagonal so matched pairs are kept
        if i > 0 and j > 0 and cost[i, j] == cost[i - 1, j - 1] + (r[i - 1] != h[j - 1]):
            if r[i - 1] == h[j - 1]:
                matched.append((ref[i - 1], hyp[j - 1]))
            else:
                subs += 1
            i, j = i - 1, j - 1
        elif i > 0 and cost[i, j] == cost[i - 1, j] + 1:
            dels += 1
            i -= 1
        else:
            ins += 1
            j -= 1
    matched.reverse()
    return WordScores(n, subs, dels, ins, matched)
