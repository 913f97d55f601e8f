"""Metrics of the diffusion generator against the held-out capture (torch for the two evaluation networks, ONNX to sample).

Every row of ``gesticulate eval generator`` is measured the same way on the held-out last 20 %
of the BEAT2 take: the capture itself, the model, the model fed shuffled audio (1 s blocks
permuted; scored against the true audio), the model without audio (the same words) and random
real clips; each figure is a mean over samples with its standard error, and each of issue #17's
targets is judged PASS or FAIL from them.

- Smoothness: p99 over frames of the wrists' acceleration, and of the finger joints'
  acceleration relative to their hand (the hand's own motion is the wrist figure).
- Likeness: FGD (Frechet distance between Gaussians fitted to embeddings of 60-frame windows,
  the embeddings from a small convolutional motion autoencoder trained on all the motion here)
  against the take's training part; diversity (mean distance between the embeddings of random
  pairs of windows); wrist speed and amplitude; head speed (relative to the hips) and finger
  speed (relative to their hand).
- BeatAlign the standard way (EMAGE / BEAT): per upper-body joint (13), speed by central
  differences, beats where ``argrelextrema(order=7)`` finds a minimum and the speed divided by
  the joint's mean speed in the training capture is above 0.1; per joint the mean over speech
  onsets (librosa) of exp(-d^2 / 2 sigma^2), d the distance to the joint's nearest beat, sigma
  0.3 s; averaged over the 13 joints; 2 s trimmed at each end.
- Lagged coupling (the second coupling measure): Pearson r between speech log-energy and
  upper-body speed with the motion leading by 0-0.5 s, per lag; a row's figure is the largest
  |mean r| over the lags, the mean over the row's samples. Lagged because gestures lead speech
  by 0.1-0.3 s; unsigned because this take's loudness-speed link changes sign between its
  training part (+0.04) and its held-out part (-0.34); the mean taken before the absolute
  value because a per-sample |r| rewards spread: samples that each follow a different shuffle
  of the speech score a larger mean |r| against the true speech than samples that all follow
  it. Speech drives a row only as far as its samples share the speech's loudness-locked speed.
- Style: a small classifier trained on Bandai motion (train takes) names the style of motion
  generated for each style prompt (top-1), with the held-out speech and without; wrist speed
  and amplitude per prompt.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from gesticulate.constants import FPS
from gesticulate.diffusion.representation import Normalizer
from gesticulate.diffusion.sampler import Conditions, Generator
from gesticulate.paths import BUILD_DIR, REPO_ROOT, beat2_take
from gesticulate.style.prompts import canonical_style
from gesticulate.training.data import Clip, load_bandai_clips, load_beat2_folder, split_clip

if TYPE_CHECKING:
    import torch

    from gesticulate.text.encoder import TextEncoder

EVAL_DIR = BUILD_DIR / "generator-eval"
WINDOW = 60
SIGMA = 0.3
WRISTS = (9, 28)  # LeftHand, RightHand
# EMAGE's 13 upper-body joints of SMPL-X on this skeleton: spine (3), neck, collars, head,
# shoulders (arms), elbows (forearms), wrists (hands).
UPPER_BODY = (1, 2, 3, 4, 6, 25, 5, 7, 26, 8, 27, 9, 28)
HEAD, HIPS = 5, 0
FINGERS = ((9, tuple(range(10, 25))), (28, tuple(range(29, 44))))  # (hand, its finger joints)
BEAT_ORDER = 7  # argrelextrema's order: a beat is the slowest frame within 7 on each side
BEAT_MOVING = 0.1  # beats count only where the joint moves: speed / its mean speed above this
TRIM_S = 2.0  # seconds left out at each end for BeatAlign (the standard protocol)
COUPLING_MAX_LAG_S = 0.5  # the lagged coupling's motion lead, 0 to this
BOOTSTRAP = 200  # resamples for the standard errors of FGD and diversity
# The classifier's styles: those with enough conversational takes (dataset-2, with dataset-1 aliases).
CLASSIFIER_STYLES = ("active", "old", "tired", "feminine", "masculinity", "normal", "childish")
STYLE_PROMPT_OF = {"active": "active", "old": "elderly", "tired": "exhausted", "feminine": "feminine",
                   "masculinity": "masculine", "normal": "normal", "childish": "youthful"}
STYLE_GAMMAS = (0.0, -2.0)  # the styled prediction alone, and amplified (manual gamma below 0)
Array = NDArray[np.float64]


# ----- plain numpy metrics -------------------------------------------------------------------

def frechet_distance(a: Array, b: Array) -> float:
    mu1, mu2 = a.mean(0), b.mean(0)
    s1, s2 = np.cov(a, rowvar=False), np.cov(b, rowvar=False)
    # tr sqrt(s1 s2) through the symmetric s1^1/2 s2 s1^1/2, whose eigenvalues are real.
    w, v = np.linalg.eigh(s1)
    r1 = (v * np.sqrt(np.clip(w, 0, None))) @ v.T
    inner = np.linalg.eigvalsh(r1 @ s2 @ r1)
    return float(np.sum((mu1 - mu2) ** 2) + np.trace(s1) + np.trace(s2) - 2 * np.sum(np.sqrt(np.clip(inner, 0, None))))


def diversity(emb: Array, pairs: int = 500, seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    i, j = rng.integers(0, len(emb), pairs), rng.integers(0, len(emb), pairs)
    keep = i != j
    return float(np.linalg.norm(emb[i[keep]] - emb[j[keep]], axis=1).mean())


def smooth(x: Array, sigma_frames: float = 2.0) -> Array:
    r = int(3 * sigma_frames)
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma_frames) ** 2)
    return np.convolve(np.pad(x, r, mode="edge"), k / k.sum(), mode="valid")


def joint_speed(positions: Array, joints: tuple[int, ...], fps: float = FPS) -> Array:
    """(T,) mean speed of ``joints`` in units per second (frame 0 copies frame 1)."""
    v = np.linalg.norm(np.diff(positions[:, list(joints)], axis=0), axis=-1).mean(axis=1) * fps
    return np.concatenate([v[:1], v])


def central_speed(positions: Array, fps: float = FPS) -> Array:
    """(T, J) speed of every joint, central differences inside, one-sided at the ends (as EMAGE's BeatAlign)."""
    if len(positions) < 2:
        return np.zeros(positions.shape[:2])
    v = np.empty(positions.shape)
    v[1:-1] = (positions[2:] - positions[:-2]) * (fps / 2)
    v[0], v[-1] = (positions[1] - positions[0]) * fps, (positions[-1] - positions[-2]) * fps
    return np.linalg.norm(v, axis=-1)


def joint_beats(speed: Array, mean_speed: float, order: int = BEAT_ORDER, moving: float = BEAT_MOVING) -> NDArray[np.int64]:
    """Frames of one joint's speed minima (``argrelextrema``) where it moves: ``speed / mean_speed > moving``."""
    from scipy.signal import argrelextrema

    minima = argrelextrema(speed, np.less, order=order)[0]
    return minima[speed[minima] / max(mean_speed, 1e-9) > moving]


def beat_align(
    positions: Array, onsets: Array, mean_speed: Array, fps: float = FPS, sigma: float = SIGMA, trim_s: float = TRIM_S,
    joints: tuple[int, ...] = UPPER_BODY,
) -> float:
    """The standard BeatAlign of motion to speech onsets (s); ``mean_speed`` (J,) per joint, from the training capture.

    Both are trimmed by ``trim_s`` at each end; a joint without beats scores 0; no onsets score 0.
    """
    lo, hi = round(trim_s * fps), len(positions) - round(trim_s * fps)
    if hi - lo < 3:
        return 0.0
    speed = central_speed(positions[lo:hi], fps)
    a = np.asarray(onsets, np.float64)
    a = a[(a >= lo / fps) & (a < hi / fps)] - lo / fps
    if len(a) == 0:
        return 0.0
    scores = []
    for j in joints:
        beats = joint_beats(speed[:, j], float(mean_speed[j])) / fps
        if len(beats) == 0:
            scores.append(0.0)
            continue
        d = np.abs(a[:, None] - beats[None, :]).min(axis=1)  # each onset to its nearest beat
        scores.append(float(np.mean(np.exp(-(d**2) / (2 * sigma**2)))))
    return float(np.mean(scores))


def lagged_correlations(log_energy: Array, positions: Array, fps: float = FPS,
                        max_lag_s: float = COUPLING_MAX_LAG_S) -> Array:
    """Signed r between smoothed log-energy and mean upper-body speed, per lag 0..max_lag_s (motion leading)."""
    n = min(len(log_energy), len(positions))
    e = smooth(np.asarray(log_energy[:n], np.float64))
    s = smooth(central_speed(positions[:n], fps)[:, list(UPPER_BODY)].mean(axis=1))
    out = np.zeros(round(max_lag_s * fps) + 1)
    for lag in range(len(out)):
        x, y = e[lag:], s[: n - lag]  # speech at t + lag against motion at t
        if len(x) > 2 and x.std() > 1e-9 and y.std() > 1e-9:
            out[lag] = float(np.corrcoef(x, y)[0, 1])
    return out


def lagged_coupling(curves: list[Array]) -> float:
    """A row's lagged coupling: the largest |mean over its samples of r| over the lags (``lagged_correlations``)."""
    return float(np.abs(np.mean(curves, axis=0)).max()) if curves else 0.0


def energy_speed_correlation(log_energy: Array, positions: Array) -> float:
    n = min(len(log_energy), len(positions))
    e, s = smooth(log_energy[:n]), smooth(joint_speed(positions[:n], WRISTS))
    if e.std() < 1e-9 or s.std() < 1e-9:
        return 0.0
    return float(np.corrcoef(e, s)[0, 1])


def wrist_stats(positions: Array) -> tuple[float, float]:
    """Mean wrist speed (cm/s) and amplitude: std of the wrists' positions relative to the hips (cm)."""
    rel = positions[:, list(WRISTS)] - positions[:, :1]
    return float(joint_speed(positions, WRISTS).mean()), float(np.linalg.norm(rel.std(axis=0), axis=-1).mean())


def wrist_acceleration(positions: Array, fps: float = FPS) -> float:
    """Mean magnitude of the wrists' second differences (cm/s^2): frame-to-frame jitter shows here first."""
    acc = np.diff(positions[:, list(WRISTS)], n=2, axis=0) * fps * fps
    return float(np.linalg.norm(acc, axis=-1).mean()) if len(acc) else 0.0


def acceleration_p99(positions: Array, joints: tuple[int, ...], fps: float = FPS, relative_to: int | None = None) -> float:
    """99th percentile over frames and ``joints`` of the acceleration magnitude (cm/s^2), optionally relative to a joint."""
    p = positions[:, list(joints)]
    if relative_to is not None:
        p = p - positions[:, relative_to : relative_to + 1]
    acc = np.linalg.norm(np.diff(p, n=2, axis=0), axis=-1) * fps * fps
    return float(np.percentile(acc, 99)) if acc.size else 0.0


def finger_acceleration_p99(positions: Array, fps: float = FPS) -> float:
    """p99 of the finger joints' acceleration relative to their hand, both hands pooled."""
    acc = []
    for hand, fingers in FINGERS:
        rel = positions[:, list(fingers)] - positions[:, hand : hand + 1]
        acc.append(np.linalg.norm(np.diff(rel, n=2, axis=0), axis=-1).ravel() * fps * fps)
    pooled = np.concatenate(acc)
    return float(np.percentile(pooled, 99)) if pooled.size else 0.0


def head_speed(positions: Array, fps: float = FPS) -> float:
    """Mean speed of the head relative to the hips (cm/s): nodding and turning, not walking."""
    rel = positions[:, HEAD] - positions[:, HIPS]
    return float(np.linalg.norm(np.diff(rel, axis=0), axis=-1).mean() * fps) if len(rel) > 1 else 0.0


def finger_speed(positions: Array, fps: float = FPS) -> float:
    """Mean speed of the finger joints relative to their hand (cm/s): 0 for frozen fingers."""
    speeds = []
    for hand, fingers in FINGERS:
        rel = positions[:, list(fingers)] - positions[:, hand : hand + 1]
        speeds.append(np.linalg.norm(np.diff(rel, axis=0), axis=-1).mean() * fps)
    return float(np.mean(speeds)) if len(positions) > 1 else 0.0


def windows_of(features: Array, stride: int = 10, length: int = WINDOW) -> Array:
    starts = range(0, max(len(features) - length, 0) + 1, stride)
    if len(features) < length:
        return np.zeros((0, length, features.shape[1]))
    return np.stack([features[s : s + length] for s in starts])


# ----- the two small evaluation networks (torch) ----------------------------------------------

@dataclass
class EvalNetConfig:
    motion_dim: int = 315
    hidden: int = 128
    latent: int = 32
    classes: int = len(CLASSIFIER_STYLES)
    window: int = WINDOW
    ae_steps: int = 600
    clf_steps: int = 600
    batch: int = 32
    seed: int = 0


def _nets(cfg: EvalNetConfig):
    import torch
    from torch import nn

    def encoder() -> nn.Module:
        return nn.Sequential(
            nn.Conv1d(cfg.motion_dim, cfg.hidden, 5, stride=2, padding=2), nn.GELU(),
            nn.Conv1d(cfg.hidden, cfg.hidden, 5, stride=2, padding=2), nn.GELU(),
            nn.Conv1d(cfg.hidden, cfg.latent, 5, stride=1, padding=2),
        )

    class AutoEncoder(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.enc = encoder()
            self.dec = nn.Sequential(
                nn.ConvTranspose1d(cfg.latent, cfg.hidden, 4, stride=2, padding=1), nn.GELU(),
                nn.ConvTranspose1d(cfg.hidden, cfg.hidden, 4, stride=2, padding=1), nn.GELU(),
                nn.Conv1d(cfg.hidden, cfg.motion_dim, 5, padding=2),
            )

        def embed(self, x: torch.Tensor) -> torch.Tensor:  # (B, T, D) -> (B, latent)
            return self.enc(x.transpose(1, 2)).mean(dim=2)

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            return self.dec(self.enc(x.transpose(1, 2))).transpose(1, 2)

    class Classifier(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.enc = encoder()
            self.head = nn.Linear(cfg.latent, cfg.classes)

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            return self.head(torch.relu(self.enc(x.transpose(1, 2))).mean(dim=2))

    return AutoEncoder(), Classifier()


def train_eval_nets(all_motion: list[Array], styled: list[Clip], normalizer: Normalizer, out: Path = EVAL_DIR,
                    cfg: EvalNetConfig | None = None) -> dict[str, float]:
    """Train the FGD autoencoder on every window of ``all_motion`` and the style classifier on ``styled``."""
    import torch

    cfg = cfg or EvalNetConfig()
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    ae, clf = _nets(cfg)
    wins = np.concatenate([windows_of(normalizer.encode(m), 5) for m in all_motion if len(m) >= cfg.window]).astype(np.float32)
    opt = torch.optim.AdamW(ae.parameters(), 1e-3)
    for _ in range(cfg.ae_steps):
        x = torch.from_numpy(wins[rng.integers(0, len(wins), cfg.batch)])
        loss = torch.nn.functional.mse_loss(ae(x), x)
        opt.zero_grad()
        loss.backward()
        opt.step()
    ae_loss = float(loss.item())
    xs, ys = [], []
    for c in styled:
        label = canonical_style(c.style or "")
        if label in CLASSIFIER_STYLES and c.frames >= cfg.window:
            w = windows_of(normalizer.encode(c.motion.astype(np.float64)), 10)
            xs.append(w)
            ys.append(np.full(len(w), CLASSIFIER_STYLES.index(label)))
    cx, cy = np.concatenate(xs).astype(np.float32), np.concatenate(ys)
    # Balanced draws: dataset-2 styles have many more takes than the dataset-1 ones merged in.
    per_class = [np.nonzero(cy == k)[0] for k in range(cfg.classes)]
    opt = torch.optim.AdamW(clf.parameters(), 1e-3, weight_decay=0.01)
    for _ in range(cfg.clf_steps):
        idx = np.array([rng.choice(per_class[k]) for k in rng.integers(0, cfg.classes, cfg.batch)])
        x = torch.from_numpy(cx[idx]) + 0.05 * torch.randn(cfg.batch, cfg.window, cfg.motion_dim)
        loss = torch.nn.functional.cross_entropy(clf(x), torch.from_numpy(cy[idx]).long())
        opt.zero_grad()
        loss.backward()
        opt.step()
    out.mkdir(parents=True, exist_ok=True)
    torch.save({"ae": ae.state_dict(), "clf": clf.state_dict(), "config": asdict(cfg)}, out / "eval_nets.pt")
    normalizer.save(out / "normalizer.npz")
    return {"autoencoder_mse": ae_loss, "classifier_loss": float(loss.item()), "windows": float(len(wins))}


def build_eval_nets(data_root: Path, normalizer: Normalizer, eval_dir: Path = EVAL_DIR) -> dict[str, float]:
    """The command's work: the autoencoder on every take here (Bandai, all contents, and the
    BEAT2 take's training part), the classifier on the Bandai training takes."""
    from gesticulate.diffusion.representation import motion_to_features
    from gesticulate.importers.catalog import find_takes
    from gesticulate.motion.motion import resample

    every = [motion_to_features(resample(t.load(), FPS)) for t in find_takes(data_root) if t.source == "bandai"]
    speech = load_beat2_folder(data_root / "beat2", None)
    every += [split_clip(c)[0].motion.astype(np.float64) for c in speech]
    return train_eval_nets(every, load_bandai_clips(data_root, "train"), normalizer, eval_dir)


class _Embedder(Protocol):
    def embed(self, x: torch.Tensor) -> torch.Tensor: ...


@dataclass
class EvalNets:
    ae: _Embedder  # the autoencoder of _nets: only its windows' embedding is used here
    clf: Callable[[torch.Tensor], torch.Tensor]  # the style classifier of _nets: windows to logits
    normalizer: Normalizer

    @classmethod
    def load(cls, folder: Path = EVAL_DIR) -> EvalNets:
        import torch

        state = torch.load(folder / "eval_nets.pt")
        ae, clf = _nets(EvalNetConfig(**state["config"]))
        ae.load_state_dict(state["ae"])
        clf.load_state_dict(state["clf"])
        return cls(ae.eval(), clf.eval(), Normalizer.load(folder / "normalizer.npz"))

    def _windows(self, features: list[Array]) -> NDArray[np.float32]:
        # Short takes hold their last pose to fill one window.
        padded = [f if len(f) >= WINDOW else np.concatenate([f, np.repeat(f[-1:], WINDOW - len(f), 0)]) for f in features]
        wins = [windows_of(self.normalizer.encode(f), 10) for f in padded]
        return np.concatenate([w for w in wins if len(w)]).astype(np.float32)

    def embed(self, features: list[Array]) -> Array:
        import torch

        with torch.no_grad():
            return self.ae.embed(torch.from_numpy(self._windows(features))).numpy().astype(np.float64)

    def classify(self, features: list[Array]) -> NDArray[np.int64]:
        import torch

        with torch.no_grad():
            return self.clf(torch.from_numpy(self._windows(features))).argmax(dim=1).numpy()


# ----- the evaluation --------------------------------------------------------------------------

def _positions(features: Array) -> Array:
    from gesticulate.diffusion.representation import features_to_motion
    from gesticulate.skeleton import canonical_skeleton

    return features_to_motion(features, canonical_skeleton()).positions()


def _standard_error(x: Array) -> float:
    return float(x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else 0.0


def _shuffle_blocks(a: NDArray[np.float32], block: int, rng: np.random.Generator) -> NDArray[np.float32]:
    blocks = [a[i : i + block] for i in range(0, len(a), block)]
    order = rng.permutation(len(blocks))
    return np.concatenate([blocks[i] for i in order])


def shuffled_speech(log_energy: Array, onsets: Array, block: int, rng: np.random.Generator,
                    fps: float = FPS) -> tuple[Array, Array]:
    """The speech's energy and onset times with its ``block``-frame blocks permuted, the same permutation for both.

    Scores the capture against speech it did not move to: the null its own coupling is judged by.
    """
    n_blocks = -(-len(log_energy) // block)
    order = rng.permutation(n_blocks)
    pieces = [log_energy[i * block : (i + 1) * block] for i in order]
    starts = np.cumsum([0] + [len(p) for p in pieces])[:-1]  # where each moved block now starts
    new_start = dict(zip(order.tolist(), starts.tolist(), strict=True))
    frames = np.asarray(onsets, np.float64) * fps
    src = np.minimum((frames // block).astype(int), n_blocks - 1)
    moved = np.array([(f - s * block + new_start[s]) / fps for f, s in zip(frames, src, strict=True)])
    return np.concatenate(pieces), np.sort(moved)


def bootstrap_se(statistic: Callable[[list[Array]], float], groups: list[Array], reps: int = BOOTSTRAP, seed: int = 0) -> float:
    """Standard error of a statistic of grouped data (one group per sample, or per window), the groups resampled."""
    if len(groups) < 2:
        return 0.0
    rng = np.random.default_rng(seed)
    values = [statistic([groups[i] for i in rng.integers(0, len(groups), len(groups))]) for _ in range(reps)]
    return float(np.std(values, ddof=1))


@dataclass(frozen=True)
class HeldOutSpeech:
    """The BEAT2 take's held-out segment as every speech measure needs it."""

    motion: Array  # (n, D) raw features of the capture
    train_motion: Array  # the take's training part (the FGD reference)
    audio: NDArray[np.float32]  # (n, 44) normalised speech features
    text: NDArray[np.float32]  # (n, 384) word-aligned text features
    onsets: NDArray[np.float64]  # librosa onset times, s
    log_energy: NDArray[np.float64]  # (n,)

    @property
    def frames(self) -> int:
        return len(self.motion)


def held_out_speech(data_root: Path, speech: Clip, encoder: TextEncoder) -> HeldOutSpeech:
    import librosa

    from gesticulate.audio.features import audio_features, energy
    from gesticulate.text.frames import frame_text_features

    train_part, held = split_clip(speech)
    if held.audio is None:  # speech_clip computes every speech take's audio features
        raise ValueError(f"{held.name} has no speech features")
    wave, rate = librosa.load(str(beat2_take(data_root, ".wav")), sr=16000)
    sr = int(rate)  # librosa types the rate int | float; asked for sr=16000 it is that int
    cut = round(train_part.frames / FPS * sr)
    held_wave = wave[cut : cut + int(held.frames / FPS * sr)]
    return HeldOutSpeech(
        held.motion.astype(np.float64), train_part.motion.astype(np.float64), held.audio,
        frame_text_features(list(held.words), held.frames, FPS, encoder),
        librosa.onset.onset_detect(y=held_wave, sr=sr, units="time"),
        energy(audio_features(held_wave, sr, FPS, n_frames=held.frames)),
    )


PER_SAMPLE = ("wrist_acc_p99", "finger_acc_p99", "wrist_speed_cm_s", "wrist_amplitude_cm", "head_speed_cm_s",
              "finger_speed_cm_s", "beat_align", "energy_speed_corr", "wrist_accel_mean_cm_s2")
COUPLING = ("beat_align", "lagged_coupling")
SPEECH_ROWS = ("capture", "model", "model_shuffled_audio", "model_without_audio", "random_real_clips")


def sample_measures(positions: Array, log_energy: Array, onsets: Array, mean_speed: Array) -> dict[str, float]:
    """Every per-sample figure of one motion (positions in cm) against one speech (energy per frame, onset times)."""
    speed, amplitude = wrist_stats(positions)
    return {
        "wrist_acc_p99": acceleration_p99(positions, WRISTS),
        "finger_acc_p99": finger_acceleration_p99(positions),
        "wrist_speed_cm_s": speed,
        "wrist_amplitude_cm": amplitude,
        "head_speed_cm_s": head_speed(positions),
        "finger_speed_cm_s": finger_speed(positions),
        "beat_align": beat_align(positions, onsets, mean_speed),
        "energy_speed_corr": energy_speed_correlation(log_energy, positions),
        "wrist_accel_mean_cm_s2": wrist_acceleration(positions),
    }


def summarise(measures: list[dict[str, float]], keys: tuple[str, ...] = PER_SAMPLE) -> dict[str, float]:
    """Mean and standard error over samples of each figure (``KEY`` and ``KEY_se``), and ``n``."""
    out: dict[str, float] = {"n": float(len(measures))}
    for key in keys:
        x = np.array([m[key] for m in measures])
        out[key], out[f"{key}_se"] = float(x.mean()), _standard_error(x)
    return out


def likeness(nets: EvalNets, runs: list[Array], reference: Array) -> dict[str, float]:
    """FGD against ``reference`` embeddings and diversity, with bootstrap standard errors.

    Resampled by sample where there are several, by window for the one capture.
    """
    per_run = [nets.embed([r]) for r in runs]
    groups = per_run if len(per_run) > 1 else [w[None] for w in per_run[0]]

    def fgd(g: list[Array]) -> float:
        return frechet_distance(np.concatenate(g), reference)

    def div(g: list[Array]) -> float:
        return diversity(np.concatenate(g))

    return {"FGD": fgd(groups), "FGD_se": bootstrap_se(fgd, groups), "diversity": div(groups),
            "diversity_se": bootstrap_se(div, groups)}


def speech_rows(
    gen: Generator, nets: EvalNets, speech: HeldOutSpeech, styled_train: list[Clip], steps: int, speech_seeds: int,
) -> tuple[dict[str, dict[str, float]], dict[str, float]]:
    """(rows, capture's null): capture, the model, shuffled audio, no audio and random real clips on the held-out
    speech; and the capture scored against ``speech_seeds`` block-shuffles of its speech (BeatAlign, coupling)."""
    n = speech.frames
    rng = np.random.default_rng(0)

    def sample(audio: NDArray[np.float32] | None, seed: int) -> Array:
        feats = gen.sample_features(Conditions(audio, speech.text, None, 0.0), n, None, steps, np.random.default_rng(seed))
        return gen.normalizer.decode(feats.astype(np.float64))

    pool = [c.motion.astype(np.float64) for c in styled_train] + [speech.train_motion]
    pool = [m for m in pool if len(m) >= n] or pool
    # One sample's coupling over these 12.7 s spreads widely (energy-speed r by about 0.15), so
    # the speech rows get many samples: 10 could not tell the conditions apart.
    conditions: dict[str, list[Array]] = {
        "capture": [speech.motion],
        "model": [sample(speech.audio, s) for s in range(speech_seeds)],
        "model_shuffled_audio": [sample(_shuffle_blocks(speech.audio, round(FPS), rng), s) for s in range(speech_seeds)],
        "model_without_audio": [sample(None, s) for s in range(speech_seeds)],
        "random_real_clips": [],
    }
    for _ in range(speech_seeds):
        m = pool[int(rng.integers(len(pool)))]
        start = int(rng.integers(0, max(len(m) - n, 0) + 1))
        clip = m[start : start + n]
        conditions["random_real_clips"].append(np.concatenate([clip, np.repeat(clip[-1:], n - len(clip), 0)]))
    # BeatAlign's "moving" threshold is relative to each joint's mean speed in the training capture.
    mean_speed = central_speed(_positions(speech.train_motion)).mean(axis=0)
    reference = nets.embed([speech.train_motion])
    rows = {}
    for name, runs in conditions.items():
        positions = [_positions(f) for f in runs]
        measures = [sample_measures(p, speech.log_energy, speech.onsets, mean_speed) for p in positions]
        curves = [lagged_correlations(speech.log_energy, p) for p in positions]
        rows[name] = {**likeness(nets, runs, reference), **summarise(measures),
                      "lagged_coupling": lagged_coupling(curves), "lagged_coupling_se": bootstrap_se(lagged_coupling, curves)}
    # The capture is one take, so its null is single shuffles: each scored as a row of one.
    capture = _positions(speech.motion)
    null = []
    for _ in range(speech_seeds):
        energy, onsets = shuffled_speech(speech.log_energy, speech.onsets, round(FPS), rng)
        null.append({"beat_align": beat_align(capture, onsets, mean_speed),
                     "lagged_coupling": lagged_coupling([lagged_correlations(energy, capture)])})
    capture_null = summarise(null, COUPLING)
    for key in COUPLING:
        capture_null[f"{key}_sd"] = float(np.std([m[key] for m in null], ddof=1))
    return rows, capture_null


def style_classifier_rows(
    gen: Generator, nets: EvalNets, encoder: TextEncoder, styled_held: list[Clip], speech: HeldOutSpeech, steps: int,
    seeds: int,
) -> dict[str, Any]:
    """Real held-out takes (the classifier's sanity) and generated motion per prompt, recognised by the classifier:
    with the held-out speech at gamma 0 (the issue's target), and without speech at each of ``STYLE_GAMMAS``."""
    real = [c for c in styled_held if canonical_style(c.style or "") in CLASSIFIER_STYLES]
    hits = []
    for c in real:
        pred = nets.classify([c.motion.astype(np.float64)])
        hits.append(float(np.mean(pred == CLASSIFIER_STYLES.index(canonical_style(c.style or "")))))

    def top1(cond: Conditions, frames: int, label: str) -> float:
        runs = [gen.normalizer.decode(gen.sample_features(cond, frames, None, steps, np.random.default_rng(100 + s))
                                      .astype(np.float64)) for s in range(seeds)]
        return float(np.mean(nets.classify(runs) == CLASSIFIER_STYLES.index(label)))

    style_rows: dict[str, dict[str, float]] = {}
    for label in CLASSIFIER_STYLES:
        prompt = STYLE_PROMPT_OF[label]
        style = encoder.embed([prompt])[0]
        style_rows[prompt] = {"top1_speech_gamma0": top1(Conditions(speech.audio, speech.text, style, 0.0), speech.frames, label)}
        for gamma in STYLE_GAMMAS:
            style_rows[prompt][f"top1_gamma{gamma:g}"] = top1(Conditions(None, None, style, gamma), 120, label)
    keys = ["top1_speech_gamma0", *(f"top1_gamma{g:g}" for g in STYLE_GAMMAS)]
    return {
        "real_holdout_top1": float(np.mean(hits)) if hits else 0.0,
        **{f"generated_{k}_mean": float(np.mean([r[k] for r in style_rows.values()])) for k in keys},
        "per_prompt": style_rows,
    }


WRIST_PROMPTS = ("excited", "active", "happy", "tired", "sad", "tired and sad", None)


def style_wrist_rows(
    gen: Generator, encoder: TextEncoder, speech: HeldOutSpeech, steps: int, seeds: int,
) -> dict[str, dict[str, float]]:
    """Wrist speed and amplitude per prompt, without speech and with the held-out speech."""
    rows = {}
    for prompt in WRIST_PROMPTS:
        style = encoder.embed([prompt])[0] if prompt else None
        for with_speech in (False, True):
            cond = Conditions(speech.audio if with_speech else None, speech.text if with_speech else None, style, 0.0)
            n = speech.frames if with_speech else 120
            runs = [gen.normalizer.decode(gen.sample_features(cond, n, None, steps, np.random.default_rng(200 + s))
                                          .astype(np.float64)) for s in range(seeds)]
            stats = np.array([wrist_stats(_positions(f)) for f in runs])
            rows[f"{prompt or '(none)'}{' +speech' if with_speech else ''}"] = {
                "wrist_speed_cm_s": float(stats[:, 0].mean()), "wrist_amplitude_cm": float(stats[:, 1].mean())}
    return rows


# ----- issue #17's targets ---------------------------------------------------------------------

def _ratio_target(name: str, value: float, reference: float, lo: float, hi: float) -> dict[str, Any]:
    ratio = value / reference if reference else float("inf")
    return {"target": name, "figure": f"{value:.3g} vs capture {reference:.3g} ({ratio:.2f}x)", "passed": bool(lo <= ratio <= hi)}


def _beats_target(name: str, a: dict[str, float], b: dict[str, float], key: str, margin: float = 3.0) -> dict[str, Any]:
    # In standard errors of the difference of the two means (both rows have their own spread).
    se = float(np.hypot(a[f"{key}_se"], b[f"{key}_se"]))
    z = (a[key] - b[key]) / se if se > 0 else 0.0
    return {"target": name, "figure": f"{a[key]:.4f} vs {b[key]:.4f}: {z:+.1f} SE", "passed": bool(z >= margin)}


def judge_targets(report: dict) -> list[dict[str, Any]]:
    """PASS/FAIL of each of issue #17's targets that this command measures (the speed target is the benchmark's)."""
    rows = report["speech"]
    cap, model, shuffled, silent = (rows[k] for k in ("capture", "model", "model_shuffled_audio", "model_without_audio"))
    inf = float("inf")
    out = [
        _ratio_target("wrist acceleration p99 <= 1.3x capture's", model["wrist_acc_p99"], cap["wrist_acc_p99"], 0.0, 1.3),
        _ratio_target("finger acceleration p99 <= 1.5x capture's", model["finger_acc_p99"], cap["finger_acc_p99"], 0.0, 1.5),
        _ratio_target("FGD <= 2x capture's", model["FGD"], cap["FGD"], 0.0, 2.0),
        _ratio_target("diversity >= 0.8x capture's", model["diversity"], cap["diversity"], 0.8, inf),
        _ratio_target("wrist speed within 25 % of capture's", model["wrist_speed_cm_s"], cap["wrist_speed_cm_s"], 0.75, 1.25),
        _ratio_target("wrist amplitude within 25 %", model["wrist_amplitude_cm"], cap["wrist_amplitude_cm"], 0.75, 1.25),
        _ratio_target("head speed within 30 %", model["head_speed_cm_s"], cap["head_speed_cm_s"], 0.7, 1.3),
        _ratio_target("finger speed within 30 %", model["finger_speed_cm_s"], cap["finger_speed_cm_s"], 0.7, 1.3),
    ]
    for key, label in (("beat_align", "BeatAlign"), ("lagged_coupling", "lagged coupling")):
        out.append(_beats_target(f"{label}: model beats shuffled audio by >= 3 SE", model, shuffled, key))
        out.append(_beats_target(f"{label}: model beats no audio by >= 3 SE", model, silent, key))
    style = report["style_classifier"]
    per = [r["top1_speech_gamma0"] for r in style["per_prompt"].values()]
    out.append({"target": "style top-1 mean >= 0.80 (gamma 0, with speech)",
                "figure": f"{style['generated_top1_speech_gamma0_mean']:.2f}",
                "passed": bool(style["generated_top1_speech_gamma0_mean"] >= 0.80)})
    out.append({"target": "style top-1 of each style >= 0.60", "figure": f"lowest {min(per):.2f}",
                "passed": bool(min(per) >= 0.60)})
    wr = report["style_wrists"]
    fast = [wr[f"{p} +speech"] for p in ("excited", "active")]
    slow = [wr[f"{p} +speech"] for p in ("tired", "sad")]
    ordered = all(min(r[k] for r in fast) > max(r[k] for r in slow) for k in ("wrist_speed_cm_s", "wrist_amplitude_cm"))
    out.append({"target": "excited/active faster and wider than tired/sad (with speech)",
                "figure": f"{min(r['wrist_speed_cm_s'] for r in fast):.1f} vs {max(r['wrist_speed_cm_s'] for r in slow):.1f}"
                          " cm/s", "passed": bool(ordered)})
    return out


def capture_coupling(report: dict) -> dict[str, dict[str, float]]:
    """How far the capture's own coupling stands above the capture scored against shuffled speech: in standard errors
    of the shuffles' mean (the test the model rows get) and in the shuffles' spread (one take against one shuffle)."""
    cap, null = report["speech"]["capture"], report["capture_null"]
    out = {}
    for key in COUPLING:
        diff = cap[key] - null[key]
        out[key] = {"capture": cap[key], "shuffled_mean": null[key], "se": null[f"{key}_se"],
                    "z_se": diff / null[f"{key}_se"] if null[f"{key}_se"] else 0.0,
                    "z_sd": diff / null[f"{key}_sd"] if null[f"{key}_sd"] else 0.0}
    return out


def run_evaluation(data_root: Path, model_dir: Path | None = None, steps: int | None = None, seeds: int = 10,
                   eval_dir: Path = EVAL_DIR, speech_seeds: int = 60, filmstrip: Path | None = None) -> dict:
    from gesticulate.diffusion.sampler import DEFAULT_DIR
    from gesticulate.text.encoder import default_encoder

    gen = Generator.load(model_dir or DEFAULT_DIR)
    enc = default_encoder()
    takes = load_beat2_folder(data_root / "beat2", enc)
    if not takes:
        raise FileNotFoundError(f"no BEAT2 take with speech under {data_root / 'beat2'}")
    speech = held_out_speech(data_root, takes[0], enc)
    steps = steps or gen.cfg.sample_steps
    folder = (model_dir or DEFAULT_DIR).resolve()
    # The report names the model folder relative to the repository: metrics.json says nothing of this machine.
    shown = folder.relative_to(REPO_ROOT) if folder.is_relative_to(REPO_ROOT) else folder
    report: dict = {"model": str(shown), "steps": steps, "held_out_frames": speech.frames, "seeds": seeds,
                    "speech_seeds": speech_seeds}
    if filmstrip is not None:
        write_filmstrip([(f"model, sample 0\n{steps} DDIM steps", gen)], speech, filmstrip, steps)
        report["filmstrip"] = str(filmstrip)
    if not (eval_dir / "eval_nets.pt").is_file():
        report["eval_nets"] = build_eval_nets(data_root, gen.normalizer, eval_dir)
    nets = EvalNets.load(eval_dir)
    report["speech"], report["capture_null"] = speech_rows(gen, nets, speech, load_bandai_clips(data_root, "train"), steps,
                                                           speech_seeds)
    report["style_classifier"] = style_classifier_rows(gen, nets, enc, load_bandai_clips(data_root, "holdout"), speech,
                                                       steps, seeds)
    report["style_wrists"] = style_wrist_rows(gen, enc, speech, steps, seeds)
    report["capture_coupling"] = capture_coupling(report)
    report["targets"] = judge_targets(report)
    return report


FILMSTRIP_START_S, FILMSTRIP_SECONDS = 2.0, 8.0


def write_filmstrip(models: list[tuple[str, Generator]], speech: HeldOutSpeech, path: Path, steps: int | None = None,
                    seed: int = 0) -> None:
    """Capture and each model (its sample ``seed``, no prompt) on 8 s of the held-out speech, its loudness under them."""
    from gesticulate.diffusion.representation import features_to_motion
    from gesticulate.evaluation.filmstrip import draw_filmstrip
    from gesticulate.skeleton import canonical_skeleton

    rows = [("capture\n(held out)", features_to_motion(speech.motion, canonical_skeleton(), FPS))]
    for label, gen in models:
        feats = gen.sample_features(Conditions(speech.audio, speech.text, None, 0.0), speech.frames, None,
                                    steps or gen.cfg.sample_steps, np.random.default_rng(seed))
        rows.append((label, features_to_motion(gen.normalizer.decode(feats.astype(np.float64)), canonical_skeleton(), FPS)))
    draw_filmstrip(rows, path, FILMSTRIP_START_S, FILMSTRIP_SECONDS, loudness=(speech.log_energy, FPS),
                   loudness_label="speech loudness (log energy); seconds from the start of the held-out part")


def _pm(r: dict, key: str, digits: int) -> str:
    return f"{r[key]:.{digits}f} +- {r[f'{key}_se']:.{digits}f}"


def format_report(report: dict) -> str:
    lines = [f"model {report.get('model', '?')}, {report.get('steps', '?')} DDIM steps; held-out speech: "
             f"{report['held_out_frames']} frames, {report['speech_seeds']} samples per condition "
             f"(+- one standard error; capture is one take: FGD and diversity resampled by window); "
             f"style: {report['seeds']} samples per prompt"]
    rows = report["speech"]
    lines.append(f"{'condition':22s} {'FGD':>16s} {'diversity':>13s} {'wrist acc p99':>15s} {'finger acc p99':>15s} "
                 f"{'wrist cm/s':>12s} {'wrist ampl cm':>13s} {'head cm/s':>11s} {'finger cm/s':>11s}")
    for name, r in rows.items():
        lines.append(f"{name:22s} {_pm(r, 'FGD', 1):>16s} {_pm(r, 'diversity', 1):>13s} {_pm(r, 'wrist_acc_p99', 0):>15s} "
                     f"{_pm(r, 'finger_acc_p99', 0):>15s} {_pm(r, 'wrist_speed_cm_s', 1):>12s} "
                     f"{_pm(r, 'wrist_amplitude_cm', 1):>13s} {_pm(r, 'head_speed_cm_s', 1):>11s} "
                     f"{_pm(r, 'finger_speed_cm_s', 1):>11s}")
    lines.append(f"{'condition':22s} {'BeatAlign':>17s} {'lagged coupling':>17s} {'E-S corr':>17s} {'wrist acc mean':>15s}")
    for name, r in rows.items():
        lines.append(f"{name:22s} {_pm(r, 'beat_align', 4):>17s} {_pm(r, 'lagged_coupling', 4):>17s} "
                     f"{_pm(r, 'energy_speed_corr', 4):>17s} {_pm(r, 'wrist_accel_mean_cm_s2', 0):>15s}")
    for key, c in report.get("capture_coupling", {}).items():
        lines.append(f"capture's own {key}: {c['capture']:.4f} against shuffled speech {c['shuffled_mean']:.4f} +- {c['se']:.4f}"
                     f" ({c['z_se']:+.1f} SE of the shuffles' mean, {c['z_sd']:+.1f} of one shuffle's spread)")
    sc = report["style_classifier"]
    lines.append(f"style classifier: real held-out top-1 {sc['real_holdout_top1']:.2f}; generated top-1 "
                 f"with speech gamma 0: {sc['generated_top1_speech_gamma0_mean']:.2f}, without speech "
                 + ", ".join(f"gamma {g:g}: {sc[f'generated_top1_gamma{g:g}_mean']:.2f}" for g in STYLE_GAMMAS))
    for prompt, r in sc["per_prompt"].items():
        lines.append(f"  {prompt:12s} " + "  ".join(f"{k} {v:.2f}" for k, v in r.items()))
    lines.append(f"{'prompt':24s} {'wrist cm/s':>10s} {'amplitude cm':>12s}")
    for prompt, r in report["style_wrists"].items():
        lines.append(f"{prompt:24s} {r['wrist_speed_cm_s']:10.1f} {r['wrist_amplitude_cm']:12.1f}")
    targets = report.get("targets", [])
    lines.append(f"issue #17 targets: {sum(t['passed'] for t in targets)} of {len(targets)} pass "
                 "(speed: benchmarks/bench_generator.py)")
    for t in targets:
        lines.append(f"  {'PASS' if t['passed'] else 'FAIL'}  {t['target']}: {t['figure']}")
    return "\n".join(lines)
