"""Speech augmentation in the feature domain (speed, pitch, noise, room), numpy only.

Working on the cached log-mel + prosody features rather than waveforms keeps training free
of a second feature extraction per step (yin is the slow part of ``audio_features``). Each
operation undoes the log, acts on power as the physical effect would, and takes the log again.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.features import N_MELS

F0, VOICED, ENERGY, ONSET = N_MELS, N_MELS + 1, N_MELS + 2, N_MELS + 3


@dataclass(frozen=True)
class AugmentConfig:
    p_speed: float = 0.5
    speed: tuple[float, float] = (0.88, 1.12)
    p_pitch: float = 0.5
    semitones: float = 3.0
    p_noise: float = 0.5
    snr_db: tuple[float, float] = (5.0, 30.0)
    p_reverb: float = 0.3
    rt60_s: tuple[float, float] = (0.15, 0.6)
    # Noise on the text inputs, per dimension: on the unit sentence embedding (0.05 is a noise vector of norm ~1),
    # and on word features relative to each vector's RMS: regularisation that helps the text heads carry over
    # to sentences they have not seen.
    sentence_noise: float = 0.05
    word_noise: float = 0.3
    word_drop: float = 0.15  # words (and keyword hits) dropped, standing in for recogniser misses
    # The frame level sees a clip inside running speech this often: up to ``context_s`` of other clips' speech
    # before and after it, so that a frame's place in its gesture is read from the speech, not from where the
    # window ends (run-time windows are cut from running speech; the paper's test pads each clip alone).
    p_context: float = 0.5
    context_s: float = 2.0


def stretch_index(n: int, factor: float) -> NDArray[np.float64]:
    """Fractional source indices for a signal of n frames played ``factor`` times faster."""
    m = max(2, round(n / factor))
    return np.linspace(0.0, n - 1.0, m)


def take(x: NDArray, idx: NDArray) -> NDArray:
    """Linear interpolation of (T, C) rows at fractional indices."""
    lo = np.floor(idx).astype(int)
    hi = np.minimum(lo + 1, len(x) - 1)
    w = (idx - lo)[:, None]
    return (x[lo] * (1 - w) + x[hi] * w).astype(x.dtype)


def pitch_shift(f: NDArray, semitones: float) -> NDArray:
    """Move mel bands and f0 by ``semitones`` (mel bins above ~1 kHz are roughly log-spaced, so a bin shift)."""
    out = f.copy()
    octaves = semitones / 12.0
    bins = octaves * N_MELS / np.log2(7600 / 50)  # the bands span about 7.2 octaves
    src = np.clip(np.arange(N_MELS) - bins, 0, N_MELS - 1)
    lo = np.floor(src).astype(int)
    hi = np.minimum(lo + 1, N_MELS - 1)
    w = src - lo
    out[:, :N_MELS] = f[:, lo] * (1 - w) + f[:, hi] * w
    voiced = f[:, VOICED] > 0.5
    out[voiced, F0] = f[voiced, F0] + octaves
    return out


def add_noise(f: NDArray, snr_db: float, rng: np.random.Generator) -> NDArray:
    out = f.copy()
    mel = np.exp(f[:, :N_MELS])
    noise = mel.mean() / 10 ** (snr_db / 10) * rng.uniform(0.5, 1.5, size=(len(f), 1))
    out[:, :N_MELS] = np.log(mel + noise + 1e-6)
    rms2 = np.exp(2 * f[:, ENERGY])
    out[:, ENERGY] = 0.5 * np.log(rms2 + rms2.mean() / 10 ** (snr_db / 10))
    # Noise masks weak onsets and unvoices quiet frames.
    out[:, ONSET] = f[:, ONSET] * (1 - 1 / (1 + 10 ** (snr_db / 20)))
    quiet = out[:, ENERGY] < np.log(np.sqrt(rms2.mean())) - 1.5
    out[quiet, VOICED] = 0.0
    out[quiet, F0] = 0.0
    return out


def reverb(f: NDArray, rt60_s: float, fps: float = 30.0) -> NDArray:
    """A room's exponential tail: power smeared forward with -60 dB after ``rt60_s``."""
    out = f.copy()
    n = max(1, int(rt60_s * fps))
    decay = 10 ** (-6 * np.arange(n) / max(n, 1) / 1.0)  # amplitude^2 falls 60 dB over rt60
    mel = np.exp(f[:, :N_MELS])
    tail = np.stack([np.convolve(mel[:, c], decay)[: len(f)] for c in range(N_MELS)], axis=1)
    out[:, :N_MELS] = np.log(0.7 * mel + 0.3 * tail / decay.sum() * 3 + 1e-6)
    return out


def augment_speech(f: NDArray, cfg: AugmentConfig, rng: np.random.Generator) -> NDArray:
    """Pitch, noise and room on (T, 44) features; speed is applied by the caller to all streams together."""
    out = np.asarray(f, dtype=np.float32)
    if rng.random() < cfg.p_pitch:
        out = pitch_shift(out, float(rng.uniform(-cfg.semitones, cfg.semitones)))
    if rng.random() < cfg.p_reverb:
        out = reverb(out, float(rng.uniform(*cfg.rt60_s)))
    if rng.random() < cfg.p_noise:
        out = add_noise(out, float(rng.uniform(*cfg.snr_db)), rng)
    return out.astype(np.float32)
