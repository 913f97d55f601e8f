"""The one recogniser interface that both engines (transcript/whisper.py, pocketsphinx) implement.

`transcribe` says which language was heard as well as the words, because the English text
models must not read another language's words as English. `recognize_chunk` is what streaming
needs: a piece of a longer stream with the words already known before it, times in the stream's
clock. Engines are made by `gesticulate.transcript.engines.load_recognizer`, once per process.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from gesticulate.transcript.words import Word

ENGLISH = "en"
NOT_ENGLISH_NOTICE = "semantic gestures work for English speech; this take gets rhythm gestures only"


@dataclass(frozen=True)
class Transcription:
    words: list[Word]  # normalised (lower case, no punctuation), in time order
    language: str | None  # ISO 639-1 code ("en"); None when no speech was heard
    language_probability: float | None  # None: not detected (pocketsphinx only knows English)
    engine: str

    @property
    def is_english(self) -> bool:
        return self.language in (None, ENGLISH)

    def english_words(self) -> list[Word]:
        """The words the English text models may read: none when the speech is in another language."""
        return self.words if self.is_english else []

    def metadata(self) -> dict[str, object]:
        """What a take records about its recognition."""
        meta: dict[str, object] = {"asr": self.engine, "language": self.language}
        if self.language_probability is not None:
            meta["language_probability"] = round(self.language_probability, 3)
        if not self.is_english:
            meta["notice"] = NOT_ENGLISH_NOTICE
        return meta


class Recognizer(ABC):
    engine: ClassVar[str]

    @abstractmethod
    def transcribe(self, samples: np.ndarray, rate: int, context: Sequence[Word] = ()) -> Transcription:
        """Words with start/end seconds for float mono speech at any rate; `context`: words said just before."""

    def recognize(self, samples: np.ndarray, rate: int) -> list[Word]:
        return self.transcribe(samples, rate).words

    def recognize_chunk(self, samples: np.ndarray, rate: int, offset_s: float, known: Sequence[Word] = ()) -> list[Word]:
        """The words of a piece of a stream that starts at `offset_s`, given the words known before it."""
        heard = self.transcribe(samples, rate, context=known)
        return [Word(w.text, w.start + offset_s, w.end + offset_s) for w in heard.words]
