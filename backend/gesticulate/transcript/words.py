"""The word with its time span, and the text normalisation every comparison and alignment uses."""

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class Word:
    text: str
    start: float  # seconds from the start of the audio
    end: float

    @property
    def duration(self) -> float:
        return self.end - self.start


# Letters, digits and inner apostrophes ("i'll", "don't") make a word; everything else separates.
_TOKEN = re.compile(r"[^\W_]+(?:'[^\W_]+)*")


def normalize_word(word: str) -> str:
    """Lower case, punctuation stripped: "Hello," -> "hello", "I'll" -> "i'll"."""
    return " ".join(_TOKEN.findall(word.lower().replace("\u2019", "'")))


def normalize_text(text: str) -> list[str]:
    """The normalised words of a text, in order."""
    return _TOKEN.findall(text.lower().replace("\u2019", "'"))
