"""Metrics of the diffusion generator (torch for the two small evaluation networks, ONNX for sampling).

- FGD: Frechet distance between Gaussians fitted to embeddings of 60-frame windows, the
  embeddings from a small convolutional motion autoencoder trained on all the motion here.
- Diversity: mean distance between the embeddings of random pairs of windows.
- BeatAlign: for each motion beat (a local minimum of upper-body speed), exp(-d^2 / 2 sigma^2)
  with d the distance to the nearest speech onset (librosa), sigma = 0.3 s; averaged.
- Energy-speed correlation: Pearson correlation of speech log-energy and wrist speed per frame.
Speech metrics run on the held-out last 20 % of the BEAT2 take, for ground truth, the model,
the model fed shuffled audio (1 s blocks permuted; scored against the true audio) and random
real clips. Style: a small classifier trained on Bandai motion (train takes) names the style
of motion generated for each style prompt (top-1), and wrist speed / amplitude per prompt.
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
from gesticulate.paths import BUILD_DIR, beat2_take
from gesticulate.style.prompts import canonical_style
from gesticulate.training.data import Clip, load_bandai_clips, load_beat2_folder, split_clip

if TYPE_CHECKING:
    import torch

    from gesticulate.text.encoder import TextEncoder

EVAL_DIR = BUILD_DIR / "generator-eval"
WINDOW = 60
SIGMA = 0.3
WRISTS = (9, 28)  # LeftHand, RightHand
UPPER = (5, 7, 8, 9, 26, 27, 28)  # Head, arms, forearms, hands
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


def motion_beats(positions: Array, fps: float = FPS) -> Array:
    s = smooth(joint_speed(positions, UPPER, fps))
    idx = np.nonzero((s[1:-1] < s[:-2]) & (s[1:-1] <= s[2:]))[0] + 1
    return idx / fps


def beat_align(motion_beat_times: Array, audio_beat_times: Array, sigma: float = SIGMA) -> float:
    if len(motion_beat_times) == 0 or len(audio_beat_times) == 0:
        return 0.0
    d = np.abs(motion_beat_times[:, None] - audio_beat_times[None, :]).min(axis=1)
    return float(np.mean(np.exp(-(d**2) / (2 * sigma**2))))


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


def speech_rows(
    gen: Generator, nets: EvalNets, speech: HeldOutSpeech, styled_train: list[Clip], steps: int, speech_seeds: int,
) -> dict[str, dict[str, float]]:
    """Capture, the model, shuffled audio, no audio and random real clips on the held-out speech."""
    n = speech.frames
    rng = np.random.default_rng(0)

    def sample(audio: NDArray[np.float32] | None, seed: int) -> Array:
        feats = gen.sample_features(Conditions(audio, speech.text, None, 0.0), n, None, steps, np.random.default_rng(seed))
        return gen.normalizer.decode(feats.astype(np.float64))

    pool = [c.motion.astype(np.float64) for c in styled_train] + [speech.train_motion]
    pool = [m for m in pool if len(m) >= n] or pool
    # Speech metrics get more samples than the rest: one sample's energy-speed correlation over
    # these 12.7 s spreads by about 0.15, so 10 samples could not tell the conditions apart.
    conditions: dict[str, list[Array]] = {
        "ground_truth": [speech.motion],
        "model": [sample(speech.audio, s) for s in range(speech_seeds)],
        "model_shuffled_audio": [sample(_shuffle_blocks(speech.audio, 30, rng), s) for s in range(speech_seeds)],
        "model_without_audio": [sample(None, s) for s in range(speech_seeds)],
        "random_real_clips": [],
    }
    for _ in range(speech_seeds):
        m = pool[int(rng.integers(len(pool)))]
        start = int(rng.integers(0, max(len(m) - n, 0) + 1))
        clip = m[start : start + n]
        conditions["random_real_clips"].append(np.concatenate([clip, np.repeat(clip[-1:], n - len(clip), 0)]))
    reference = nets.embed([speech.train_motion])
    rows = {}
    for name, runs in conditions.items():
        positions = [_positions(f) for f in runs]
        emb = nets.embed(runs)
        ba = np.array([beat_align(motion_beats(p), speech.onsets) for p in positions])
        es = np.array([energy_speed_correlation(speech.log_energy, p) for p in positions])
        rows[name] = {
            "FGD_vs_train_speech": frechet_distance(emb, reference),
            "diversity": diversity(np.concatenate([emb, emb]) if len(emb) < 4 else emb),
            "beat_align": float(ba.mean()),
            "beat_align_se": _standard_error(ba),
            "energy_speed_corr": float(es.mean()),
            "energy_speed_corr_se": _standard_error(es),
            "wrist_speed_cm_s": float(np.mean([wrist_stats(p)[0] for p in positions])),
            "wrist_accel_cm_s2": float(np.mean([wrist_acceleration(p) for p in positions])),
        }
    return rows


def style_classifier_rows(
    gen: Generator, nets: EvalNets, encoder: TextEncoder, styled_held: list[Clip], steps: int, seeds: int,
) -> dict[str, Any]:
    """Real held-out takes (the classifier's sanity) and generated motion per prompt, recognised by the classifier."""
    real = [c for c in styled_held if canonical_style(c.style or "") in CLASSIFIER_STYLES]
    hits = []
    for c in real:
        pred = nets.classify([c.motion.astype(np.float64)])
        hits.append(float(np.mean(pred == CLASSIFIER_STYLES.index(canonical_style(c.style or "")))))
    style_rows: dict[str, dict[str, float]] = {}
    for label in CLASSIFIER_STYLES:
        prompt = STYLE_PROMPT_OF[label]
        style = encoder.embed([prompt])[0]
        style_rows[prompt] = {}
        for gamma in STYLE_GAMMAS:
            runs = [gen.normalizer.decode(gen.sample_features(Conditions(None, None, style, gamma), 120, None, steps,
                                                              np.random.default_rng(100 + s)).astype(np.float64))
                    for s in range(seeds)]
            pred = nets.classify(runs)
            style_rows[prompt][f"top1_gamma{gamma:g}"] = float(np.mean(pred == CLASSIFIER_STYLES.index(label)))
    return {
        "real_holdout_top1": float(np.mean(hits)) if hits else 0.0,
        **{f"generated_top1_mean_gamma{g:g}": float(np.mean([r[f"top1_gamma{g:g}"] for r in style_rows.values()]))
           for g in STYLE_GAMMAS},
        "per_prompt": style_rows,
    }


def style_wrist_rows(
    gen: Generator, encoder: TextEncoder, speech: HeldOutSpeech, steps: int, seeds: int,
) -> dict[str, dict[str, float]]:
    """Wrist speed and amplitude per prompt, without speech and with the held-out speech."""
    rows = {}
    for prompt in ("excited", "active", "happy", "tired", "sad", "tired and sad", None):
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


def run_evaluation(data_root: Path, model_dir: Path | None = None, steps: int | None = None, seeds: int = 10,
                   eval_dir: Path = EVAL_DIR, speech_seeds: int = 60) -> dict:
    from gesticulate.diffusion.sampler import DEFAULT_DIR
    from gesticulate.text.encoder import default_encoder

    gen = Generator.load(model_dir or DEFAULT_DIR)
    enc = default_encoder()
    takes = load_beat2_folder(data_root / "beat2", enc)
    if not takes:
        raise FileNotFoundError(f"no BEAT2 take with speech under {data_root / 'beat2'}")
    speech = held_out_speech(data_root, takes[0], enc)
    report: dict = {"held_out_frames": speech.frames, "seeds": seeds, "speech_seeds": speech_seeds}
    if not (eval_dir / "eval_nets.pt").is_file():
        report["eval_nets"] = build_eval_nets(data_root, gen.normalizer, eval_dir)
    nets = EvalNets.load(eval_dir)
    steps = steps or gen.cfg.sample_steps
    report["speech"] = speech_rows(gen, nets, speech, load_bandai_clips(data_root, "train"), steps, speech_seeds)
    report["style_classifier"] = style_classifier_rows(gen, nets, enc, load_bandai_clips(data_root, "holdout"), steps, seeds)
    report["style_wrists"] = style_wrist_rows(gen, enc, speech, steps, seeds)
    return report


def format_report(report: dict) -> str:
    lines = [f"held-out speech: {report['held_out_frames']} frames, {report['speech_seeds']} samples per condition "
             f"(+- one standard error); style: {report['seeds']} samples per prompt"]
    lines.append(f"{'condition':24s} {'FGD':>8s} {'Div':>7s} {'BeatAlign':>15s} {'E-S corr':>15s} {'wrist cm/s':>10s} "
                 f"{'cm/s2':>6s}")
    for name, r in report["speech"].items():
        ba = f"{r['beat_align']:.3f} +- {r['beat_align_se']:.3f}"
        es = f"{r['energy_speed_corr']:.3f} +- {r['energy_speed_corr_se']:.3f}"
        lines.append(f"{name:24s} {r['FGD_vs_train_speech']:8.2f} {r['diversity']:7.2f} {ba:>15s} {es:>15s} "
                     f"{r['wrist_speed_cm_s']:10.1f} {r['wrist_accel_cm_s2']:6.0f}")
    sc = report["style_classifier"]
    gen_top = ", ".join(f"gamma {g:g}: {sc[f'generated_top1_mean_gamma{g:g}']:.2f}" for g in STYLE_GAMMAS)
    lines.append(f"style classifier: real held-out top-1 {sc['real_holdout_top1']:.2f}; generated top-1 {gen_top}")
    for prompt, r in sc["per_prompt"].items():
        lines.append(f"  {prompt:12s} " + "  ".join(f"{k} {v:.2f}" for k, v in r.items()))
    lines.append(f"{'prompt':24s} {'wrist cm/s':>10s} {'amplitude cm':>12s}")
    for prompt, r in report["style_wrists"].items():
        lines.append(f"{prompt:24s} {r['wrist_speed_cm_s']:10.1f} {r['wrist_amplitude_cm']:12.1f}")
    return "\n".join(lines)
