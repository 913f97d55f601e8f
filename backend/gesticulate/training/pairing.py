"""Speech for the motion that has none: speech recordings and espeak-ng utterances, real motion time-warped to them.

The one speech take here gives 51 s of speech with motion; the Bandai motion (37 min, in
styles) has no speech. Trained on the take alone the generator does not learn that motion
follows speech: the take's own wrist speed is uncorrelated with its loudness (r = 0.02).
So, as METHOD.md's data section allows, styled windows are paired with speech: the
training part of the speech take, and sentences spoken by espeak-ng with pauses between
them; the motion's clock runs with the speech: slower in pauses, faster on loud syllables,
with a brief slowing at each onset so the motion's speed minima (its beats) fall on speech
onsets. The mean clock rate over an utterance is 1, so the motion keeps its own tempo and
style on average. espeak-ng's utterances carry no text (their words have no timings); the
recorded speech carries its own words, so that speech, words and any style prompt are seen
together, as at run time, and the words alone do not say "this is the speech take's manner".
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.features import N_MELS, SAMPLE_RATE, audio_features, normalize
from gesticulate.constants import FPS
from gesticulate.motion.filters import smooth_in_time
from gesticulate.training.data import Clip, read_wave

ENERGY, ONSET = N_MELS + 2, N_MELS + 3  # channels of the speech features
ROOT_STEPS = 2  # motion features start with the root's per-frame x and z steps (motion_to_features)


@dataclass(frozen=True)
class PairingConfig:
    utterances: int = 120
    sentences: tuple[int, int] = (2, 5)  # sentences per utterance, inclusive range
    pause_s: tuple[float, float] = (0.2, 1.2)  # silence between sentences
    words_per_minute: tuple[int, int] = (130, 200)
    silent_rate: float = 0.3  # the motion clock in silence, relative to the loudest speech (before the mean is made 1)
    onset_dip: float = 0.5  # how far the clock slows at an onset
    onset_sigma_frames: float = 1.5
    seed: int = 0


@dataclass
class PairedSpeech:
    audio: NDArray[np.float32]  # (T, 44) speech features, normalised over the utterance
    clock: NDArray[np.float64]  # (T,) motion frames advanced per speech frame, mean 1
    recorded: bool = False  # a person's recording (else espeak-ng)
    text: NDArray[np.float32] | None = None  # (T, 384) its word-aligned text features, where the words are known

    @property
    def frames(self) -> int:
        return int(self.audio.shape[0])

    @classmethod
    def of(cls, features: NDArray, cfg: PairingConfig, recorded: bool = False,
           text: NDArray[np.float32] | None = None) -> PairedSpeech:
        """From speech features (raw or normalised: the clock does not depend on their scale)."""
        return cls(normalize(features), motion_clock(features, cfg), recorded, text)


def onset_frames(features: NDArray) -> NDArray[np.int64]:
    """Frames of speech onsets: peaks of the onset-strength channel (librosa's peak picking at the frame rate)."""
    import librosa

    envelope = np.asarray(features[:, ONSET], dtype=np.float64)
    return np.asarray(librosa.onset.onset_detect(onset_envelope=envelope, sr=int(FPS), hop_length=1, units="frames"), np.int64)


def motion_clock(features: NDArray, cfg: PairingConfig) -> NDArray[np.float64]:
    """Motion frames per speech frame: from ``cfg.silent_rate`` in silence up to 1 at loud speech, dips at onsets, mean 1."""
    onsets = onset_frames(features)
    e = smooth_in_time(np.asarray(features[None, :, ENERGY, None], dtype=np.float64), 2.0)[0, :, 0]
    lo, hi = np.percentile(e, 10), np.percentile(e, 90)
    loud = np.clip((e - lo) / max(hi - lo, 1e-6), 0.0, 1.0)
    rate = cfg.silent_rate + (1.0 - cfg.silent_rate) * loud
    t = np.arange(len(rate))[:, None]
    if len(onsets):
        near = np.exp(-0.5 * ((t - onsets[None, :]) / cfg.onset_sigma_frames) ** 2).max(axis=1)
        rate = rate * (1.0 - cfg.onset_dip * near)
    return rate / rate.mean()


def warp_motion(motion: NDArray, clock: NDArray, start: float) -> NDArray[np.float32]:
    """``motion`` (raw features) read at frame ``start + cumulative clock``; root steps scaled with the clock.

    Past the last frame the last pose is held, as for short takes elsewhere.
    """
    src = start + np.concatenate([[0.0], np.cumsum(clock[:-1])])
    src = np.clip(src, 0.0, len(motion) - 1)
    i0 = np.floor(src).astype(int)
    i1 = np.minimum(i0 + 1, len(motion) - 1)
    w = (src - i0)[:, None]
    out = (1 - w) * motion[i0] + w * motion[i1]
    # Root x/z are per-frame steps: a clock running at r covers r source frames per frame.
    out[:, :ROOT_STEPS] *= clock[:, None]
    return out.astype(np.float32)


def synthesise_utterance(sentences: list[str], rng: np.random.Generator, cfg: PairingConfig, workdir: Path) -> NDArray:
    """16 kHz speech of ``sentences`` in one random voice and rate, with random pauses between them."""
    from gesticulate.library.speech import VOICES, synthesise

    voice = VOICES[int(rng.integers(len(VOICES)))]
    rate = int(rng.integers(cfg.words_per_minute[0], cfg.words_per_minute[1] + 1))
    parts = [np.zeros(int(rng.uniform(0.0, 0.5) * SAMPLE_RATE), np.float32)]
    for k, text in enumerate(sentences):
        path = workdir / f"s{k}.wav"
        synthesise(text, voice, rate, 0, path)
        parts.append(read_wave(path)[0])
        parts.append(np.zeros(int(rng.uniform(*cfg.pause_s) * SAMPLE_RATE), np.float32))
    y = np.concatenate(parts)
    # A faint noise floor, as any microphone has: digital silence would give log energies no recording shows.
    return (y + rng.normal(0.0, 1e-3, len(y))).astype(np.float32)


def synthetic_pool(texts: list[str], cfg: PairingConfig) -> list[PairedSpeech]:
    """``cfg.utterances`` espeak-ng utterances of sentences drawn from ``texts``, with their motion clocks."""
    if not texts:
        raise ValueError("no sentences to speak")
    rng = np.random.default_rng(cfg.seed)
    pool = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(cfg.utterances):
            count = int(rng.integers(cfg.sentences[0], cfg.sentences[1] + 1))
            chosen = [texts[int(i)] for i in rng.choice(len(texts), size=min(count, len(texts)), replace=False)]
            y = synthesise_utterance(chosen, rng, cfg, Path(tmp))
            pool.append(PairedSpeech.of(audio_features(y, SAMPLE_RATE, FPS), cfg))
    return pool


def recorded_pool(clips: list[Clip], cfg: PairingConfig) -> list[PairedSpeech]:
    """The speech of ``clips`` with its words, each recording once (a mirrored clip shares its original's audio)."""
    seen: dict[int, Clip] = {}
    for c in clips:
        if c.audio is not None:
            seen.setdefault(id(c.audio), c)
    return [PairedSpeech.of(c.audio, cfg, recorded=True, text=c.text) for c in seen.values() if c.audio is not None]


def pick_weights(pool: list[PairedSpeech], recorded_share: float) -> NDArray[np.float64]:
    """Probabilities to draw each entry: by length within its kind, ``recorded_share`` for the recorded kind in all."""
    frames = np.array([max(u.frames, 1) for u in pool], dtype=np.float64)
    recorded = np.array([u.recorded for u in pool])
    if recorded.all() or not recorded.any():
        return frames / frames.sum()
    share = np.where(recorded, recorded_share, 1 - recorded_share)
    return share * frames / np.where(recorded, frames[recorded].sum(), frames[~recorded].sum())


def library_sentences() -> list[str]:
    """Every example sentence of the gesture library's types: plain conversational English to speak."""
    from gesticulate.library.texts import load_texts

    return sorted({s for t in load_texts().types.values() for s in t.sentences})
