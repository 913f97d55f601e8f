"""Log-mel and prosody features of 16 kHz speech, resampled to the motion frame rate (librosa).

Per frame (44 channels): 40 log-mel bands, log f0 in octaves above 55 Hz (0 where unvoiced),
a voicing flag, log energy, onset strength. ``normalize`` standardises one utterance, so that
recordings of different gain and speakers (and TTS) look alike to the generator.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gesticulate.constants import FPS

SAMPLE_RATE = 16000
N_MELS = 40
FEATURE_DIM = N_MELS + 4
HOP = 160  # 10 ms analysis hop, then interpolated to the motion's frame times
Array = NDArray[np.float32]


def n_frames_for(n_samples: int, sr: int = SAMPLE_RATE, fps: float = FPS) -> int:
    return int(np.floor(n_samples / sr * fps + 1e-6))


CHUNK_S = 30.0  # longer audio is analysed in pieces, so memory stays flat however long the take
PAD_S = 1.0  # context analysed on each side of a piece and then dropped


def audio_features(wave: NDArray, sr: int = SAMPLE_RATE, fps: float = FPS, n_frames: int | None = None) -> Array:
    """(n_frames, 44) features at times ``i / fps``; ``n_frames`` defaults to the audio's length."""
    if sr != SAMPLE_RATE:
        raise ValueError(f"expected {SAMPLE_RATE} Hz audio, got {sr} Hz (resample first)")
    y = np.asarray(wave, dtype=np.float32).reshape(-1)
    n_out = n_frames_for(len(y), sr, fps) if n_frames is None else n_frames
    chunk, pad = int(CHUNK_S * sr), int(PAD_S * sr)
    times, feats = [], []
    for start in range(0, max(len(y), 1), chunk):
        lo = max(0, start - pad)
        t, f = analyse_piece(y[lo : start + chunk + pad], sr)
        t = t + lo / sr
        keep = (t >= start / sr) & (t < (start + chunk) / sr) if len(y) > chunk else np.ones(len(t), bool)
        times.append(t[keep])
        feats.append(f[keep])
    src_t, src = np.concatenate(times), np.concatenate(feats)
    dst_t = np.arange(n_out) / fps
    out = np.stack([np.interp(dst_t, src_t, src[:, c]) for c in range(src.shape[1])], axis=1)
    return out.astype(np.float32)


def analyse_piece(y: NDArray, sr: int) -> tuple[NDArray, NDArray]:
    """Hop times (s) and the 44 channels at each 10 ms hop of one piece of audio."""
    import librosa

    if len(y) < 2048:
        y = np.pad(y, (0, 2048 - len(y)))
    mel = librosa.feature.melspectrogram(y=y, sr=sr, n_fft=1024, hop_length=HOP, n_mels=N_MELS, fmin=50, fmax=7600)
    log_mel = np.log(mel + 1e-6)
    rms = librosa.feature.rms(y=y, frame_length=1024, hop_length=HOP)[0]
    log_energy = np.log(rms + 1e-5)
    onset = librosa.onset.onset_strength(y=y, sr=sr, hop_length=HOP, n_fft=1024)
    f0 = librosa.yin(y, fmin=60, fmax=400, sr=sr, frame_length=1024, hop_length=HOP)
    # yin always answers; call a frame voiced where it is loud enough and f0 is not pinned to a bound.
    voiced = (rms > 0.1 * np.median(rms[rms > 0]) if np.any(rms > 0) else rms > 0) & (f0 > 62) & (f0 < 395)
    n = min(log_mel.shape[1], len(log_energy), len(onset), len(f0))
    log_f0 = np.where(voiced[:n], np.log2(f0[:n] / 55.0), 0.0)
    feats = np.concatenate(
        [log_mel[:, :n].T, log_f0[:, None], voiced[:n, None].astype(np.float64), log_energy[:n, None], onset[:n, None]], axis=1
    )
    return np.arange(n) * HOP / sr, feats


def normalize(features: NDArray) -> Array:
    """Zero mean, unit std per channel over one utterance (the voicing flag is left as 0/1)."""
    f = np.asarray(features, dtype=np.float32).copy()
    if len(f) == 0:
        return f
    cols = [c for c in range(f.shape[1]) if c != N_MELS + 1]
    mean = f[:, cols].mean(axis=0)
    std = f[:, cols].std(axis=0)
    f[:, cols] = (f[:, cols] - mean) / np.maximum(std, 1e-3)
    return f


def energy(features: NDArray) -> NDArray[np.float64]:
    """The log-energy channel, for metrics."""
    return np.asarray(features)[:, N_MELS + 2].astype(np.float64)
