"""Test speech: espeak-ng phrases laid out at known times, so the true phrase times are known exactly."""

from __future__ import annotations

import subprocess
from dataclasses import dataclass

import numpy as np

from gesticulate.audio.decode import decode_audio
from gesticulate.transcript.words import Word

RATE = 16000


@dataclass(frozen=True)
class Speech:
    samples: np.ndarray
    phrases: list[str]
    spans: list[tuple[float, float]]  # true start/end of each phrase (espeak-ng's own silence trimmed)

    @property
    def text(self) -> str:
        return " ".join(self.phrases)


def say(text: str) -> np.ndarray:
    wav = subprocess.run(["espeak-ng", "--stdout", "-v", "en-us", "-s", "150", text], capture_output=True, check=True).stdout
    x = decode_audio(wav).samples
    loud = np.flatnonzero(np.abs(x) > 0.01)
    return x[loud[0] : loud[-1] + 1]


def lay_out(phrases: list[str], gaps: list[float], lead: float = 0.5) -> Speech:
    parts, spans, t = [np.zeros(round(lead * RATE), np.float32)], [], lead
    for phrase, gap in zip(phrases, gaps, strict=True):
        x = say(phrase)
        spans.append((t, t + len(x) / RATE))
        parts += [x, np.zeros(round(gap * RATE), np.float32)]
        t += len(x) / RATE + gap
    # A little noise: real rooms are never digitally silent, and the VAD floor must cope.
    samples = np.concatenate(parts)
    samples += np.random.default_rng(0).normal(0, 1e-3, len(samples)).astype(np.float32)
    return Speech(samples, phrases, spans)




def inside(word: Word, spans: list[tuple[float, float]], slack: float) -> bool:
    return any(a - slack <= word.start and word.end <= b + slack for a, b in spans)
