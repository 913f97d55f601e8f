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


def say_in(text: str, voice: str, pitch: int = 50, speed: int = 160) -> np.ndarray:
    wav = subprocess.run(["espeak-ng", "--stdout", "-v", voice, "-p", str(pitch), "-s", str(speed), text],
                         capture_output=True, check=True).stdout
    return decode_audio(wav).samples


BABBLE_SENTENCES = [
    "the committee will meet again next week to discuss the budget",
    "my brother bought a new car and drove it to the coast",
    "please remember to water the plants while i am away",
    "the weather has been unusually warm for this time of year",
    "we should leave early if we want to catch the train",
    "she told me a story about her grandmother in the village",
    "the children played football in the park until it got dark",
    "i think the restaurant on the corner has closed down",
]
BABBLE_VOICES = ["en-us", "en-gb", "en-gb-scotland", "en-us+f3", "en-gb+f4", "en-029", "en-gb-x-rp+m2", "en-us-nyc"]


def babble(seconds: float, seed: int = 0) -> np.ndarray:
    """Eight espeak-ng talkers at once, each at the same loudness: speech-like, no word intelligible."""
    rng = np.random.default_rng(seed)
    n = round(seconds * RATE)
    mix = np.zeros(n)
    for voice in BABBLE_VOICES:
        parts: list[np.ndarray] = []
        while sum(len(p) for p in parts) < n + RATE:
            text = " ".join(rng.permutation(BABBLE_SENTENCES)[:3])
            parts.append(say_in(text, voice, int(rng.integers(30, 70)), int(rng.integers(140, 190))))
        talker = np.concatenate(parts)
        start = int(rng.integers(0, RATE))
        talker = talker[start : start + n]
        mix += talker / (np.sqrt(np.mean(talker**2)) + 1e-9)
    return (0.1 * mix / np.sqrt(np.mean(mix**2))).astype(np.float32)


def organ(seconds: float) -> np.ndarray:
    """A melody of steady harmonic notes shaped by vowel-like formants: Silero VAD takes it for speech."""
    t = np.arange(round(seconds * RATE)) / RATE
    melody = [220, 247, 262, 294, 330, 294, 262, 247, 220, 196, 220, 262, 294, 330, 349, 330, 294, 262, 247, 220]
    out = np.zeros_like(t)
    bounds = np.linspace(0, len(t), len(melody) + 1).astype(int)
    for f, a, b in zip(melody, bounds[:-1], bounds[1:], strict=True):
        tt = t[a:b] - t[a]
        note = sum((np.exp(-(((k * f) - 700) / 400) ** 2) + 0.5 * np.exp(-(((k * f) - 1200) / 300) ** 2))
                   * np.sin(2 * np.pi * k * f * tt) for k in range(1, 30))
        out[a:b] = note * np.minimum(1, tt / 0.05) * np.minimum(1, (tt[-1] - tt) / 0.05)
    return (0.3 * out / np.abs(out).max()).astype(np.float32)


def band(seconds: float, seed: int = 0) -> np.ndarray:
    """Decaying harmonic chords over noise-burst drums, four beats a second."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds * RATE)) / RATE
    x = np.zeros_like(t)
    for i in range(int(seconds * 4)):
        a = round(i * 0.25 * RATE)
        tt = t[a:] - t[a]
        x[a:] += rng.normal(0, 1, len(tt)) * np.exp(-40 * tt) * (0.5 if i % 2 == 0 else 0.2)
    for i, f in enumerate([262, 330, 392, 349, 440, 523, 392, 330] * int(np.ceil(seconds / 3.2))):
        a = round(i * 0.4 * RATE)
        if a >= len(t):
            break
        tt = t[a:] - t[a]
        x[a:] += sum(np.sin(2 * np.pi * f * k * tt) / k for k in range(1, 8)) * np.exp(-2 * tt)
    return (0.3 * x / np.abs(x).max()).astype(np.float32)
