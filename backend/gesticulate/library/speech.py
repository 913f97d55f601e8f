"""Speech for each example sentence with espeak-ng, as long as the unit's motion.

As in the paper, the speaking rate is tuned until the audio lasts as long as the
gesture. espeak's duration at rate ``s`` (words per minute) is close to ``a + b / s``
(pauses plus words), so two syntheses fit ``a`` and ``b`` and a third checks the rate
solved for the target; a few secant steps follow when it misses. Motions too long for
espeak's slowest rate get longer pauses between words (``-g``). Voices and pitches
rotate over the sentences so the library speaks with several voices.

The audio is a build cache (``build/library-audio/``), never committed; the manifest
records the voice, pitch, rate, gap and resulting length of every sentence.
"""

from __future__ import annotations

import shutil
import subprocess
import wave
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from gesticulate.library.store import GestureUnit, Speech

ESPEAK = "espeak-ng"
MIN_RATE, MAX_RATE = 80, 450
TOLERANCE = 0.05  # aim inside 5 % so the 10 % promise holds with margin


@dataclass(frozen=True)
class Voice:
    name: str
    pitch: int


VOICES = (Voice("en-us+m3", 42), Voice("en-gb+f3", 62), Voice("en-us+f4", 54), Voice("en-gb-x-rp+m1", 35))


def espeak_available() -> bool:
    return shutil.which(ESPEAK) is not None


def espeak_version() -> str:
    """e.g. "1.51": the manifest records it, as other versions speak at other lengths."""
    out = subprocess.run([ESPEAK, "--version"], check=True, capture_output=True, text=True).stdout
    words = out.split()
    return words[words.index("text-to-speech:") + 1] if "text-to-speech:" in words else out.strip()


def synthesise(text: str, voice: Voice, rate: int, gap: int, path: Path) -> float:
    """Write a WAV and return its length in seconds."""
    cmd = [ESPEAK, "-v", voice.name, "-p", str(voice.pitch), "-s", str(rate), "-g", str(gap), "-w", str(path), text]
    subprocess.run(cmd, check=True, capture_output=True)
    with wave.open(str(path), "rb") as w:
        return w.getnframes() / float(w.getframerate())


def fit_rate(text: str, voice: Voice, target: float, path: Path) -> Speech:
    """The rate (and, if need be, word gap) that makes ``text`` last ``target`` seconds."""
    tried: dict[tuple[int, int], float] = {}
    last: list[tuple[int, int]] = []

    def say(rate: int, gap: int = 0) -> float:
        if (rate, gap) not in tried:
            tried[(rate, gap)] = synthesise(text, voice, rate, gap, path)
        last.append((rate, gap))
        return tried[(rate, gap)]

    def close(d: float) -> bool:
        return abs(d - target) <= TOLERANCE * target

    pts = [(140, say(140)), (260, say(260))]
    for _ in range(6):
        (ra, da), (rb, db) = pts[-2], pts[-1]
        if close(db) or ra == rb:
            break
        # Secant in 1/rate, where duration is close to linear.
        slope = (db - da) / (1.0 / rb - 1.0 / ra)
        if slope <= 0:
            break
        inv = 1.0 / rb + (target - db) / slope
        rate = MAX_RATE if inv <= 0 else round(min(max(1.0 / inv, MIN_RATE), MAX_RATE))
        if any(r == rate for r, _ in pts):
            break
        pts.append((rate, say(rate)))
    if min(tried.values()) < target and not any(close(d) for d in tried.values()) and say(MIN_RATE) < target:
        # Slowest rate still too short: lengthen the pauses between words. Duration grows
        # linearly with the gap (-g, in 10 ms units at the normal rate), so fit the line.
        d0, probe = say(MIN_RATE), 20
        gap = probe
        for _ in range(3):
            dg = say(MIN_RATE, gap)
            if close(dg):
                break
            per_unit = (dg - d0) / gap
            if per_unit <= 0:
                break
            gap = max(1, round((target - d0) / per_unit))
    best = min(tried, key=lambda key: (abs(tried[key] - target), key))
    if last[-1] != best:
        synthesise(text, voice, best[0], best[1], path)
    return Speech(sentence=0, voice=voice.name, pitch=voice.pitch, rate=best[0], gap=best[1], seconds=round(tried[best], 3))


def synthesise_units(units: list[GestureUnit], audio_dir: Path, workers: int = 4) -> dict[str, list[Speech]]:
    """Speech for every sentence of every unit, written as ``audio_dir/<unit id>_<k>.wav``."""
    if not espeak_available():
        raise FileNotFoundError("espeak-ng is not installed (Debian package espeak-ng)")
    audio_dir.mkdir(parents=True, exist_ok=True)
    jobs = []
    n = 0
    for u in units:
        for k, text in enumerate(u.sentences):
            jobs.append((u.id, k, text, VOICES[n % len(VOICES)], u.duration))
            n += 1

    def run(job: tuple[str, int, str, Voice, float]) -> tuple[str, Speech]:
        uid, k, text, voice, target = job
        s = fit_rate(text, voice, target, audio_dir / f"{uid}_{k}.wav")
        return uid, Speech(k, s.voice, s.pitch, s.rate, s.gap, s.seconds)

    out: dict[str, list[Speech]] = {u.id: [] for u in units}
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for uid, speech in pool.map(run, jobs):
            out[uid].append(speech)
    return out
