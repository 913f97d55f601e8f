"""Run-time sampling of the generator: numpy + onnxruntime, never torch.

Runs are tiled by windows of ``cfg.window`` frames; each window after the first starts with
the last ``cfg.seed_frames`` frames of the one before, given to the model as seed frames and
held fixed by inpainting, so that windows join without a seam. Style guidance blends the
styled and unstyled predictions (METHOD.md eq. 23) in one batch of two.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.features import FEATURE_DIM, normalize
from gesticulate.diffusion.config import GeneratorConfig
from gesticulate.diffusion.representation import MotionBasis, Normalizer, features_to_motion, motion_to_features
from gesticulate.diffusion.scheduler import DDIMScheduler
from gesticulate.motion.motion import Motion, resample
from gesticulate.skeleton import canonical_skeleton
from gesticulate.text.encoder import EMBED_DIM, TextEncoder
from gesticulate.text.frames import Word, frame_text_features

DEFAULT_DIR = Path(__file__).resolve().parents[3] / "models" / "generator"
# Manual gamma may go below 0: eq. 23 then extrapolates away from the unstyled prediction
# (classifier-free guidance with scale 1 - gamma), which strengthens the style; the
# automatic gamma of eq. 24 stays within [0, 1].
GAMMA_MIN = -2.0
# Frames over which the difference between a given frame and the sample there fades out beside it.
RESIDUAL_FADE_FRAMES = 10
Denoise = Callable[[dict[str, np.ndarray]], np.ndarray]
Array = NDArray[np.float32]


def onnx_denoiser(path: Path, threads: int = 2) -> Denoise:
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.inter_op_num_threads = 1
    # Spinning worker threads starve each other on a busy machine; sleeping ones cost little here.
    opts.add_session_config_entry("session.intra_op.allow_spinning", "0")
    session = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])

    def run(inputs: dict[str, np.ndarray]) -> np.ndarray:
        return session.run(["x0"], inputs)[0]

    return run


@dataclass
class Conditions:
    """Per-frame conditions of a whole run, already at the model's frame rate."""

    audio: Array | None  # (T, 44) normalised speech features
    text: Array | None  # (T, 384) word-aligned text features
    style: Array | None  # (384,) prompt embedding
    gamma: float = 0.0  # eq. 23: 0 = the styled prediction, 1 = no style, < 0 = amplified style

    def delayed(self, n: int) -> Conditions:
        """The same conditions starting ``n`` frames later (zeros in front), for frames before the run's first."""
        if n <= 0:
            return self
        return Conditions(
            None if self.audio is None else pad_front(self.audio, n), None if self.text is None else pad_front(self.text, n),
            self.style, self.gamma,
        )


@dataclass
class Generator:
    cfg: GeneratorConfig
    normalizer: Normalizer
    denoise: Denoise
    encoder: TextEncoder | None = None
    basis: MotionBasis | None = None  # the denoiser's axes, where it works on fewer than the features

    def __post_init__(self) -> None:
        if (self.basis is None) != (self.cfg.basis_dims == 0):
            raise ValueError("a generator configured with a motion basis needs one (basis.npz), and one without none")

    @classmethod
    def load(cls, model_dir: Path = DEFAULT_DIR, threads: int = 1, encoder: TextEncoder | None = None) -> Generator:
        cfg = GeneratorConfig.load(model_dir / "config.json")
        denoise = onnx_denoiser(model_dir / "denoiser.onnx", threads)
        basis = MotionBasis.load(model_dir / "basis.npz") if cfg.basis_dims else None
        return cls(cfg, Normalizer.load(model_dir / "normalizer.npz"), denoise, encoder, basis)

    @property
    def feature_dim(self) -> int:
        """Channels of the normalised features every method here takes and returns."""
        return int(self.normalizer.mean.shape[0])

    def _text_encoder(self) -> TextEncoder:
        if self.encoder is None:
            from gesticulate.text.encoder import default_encoder

            self.encoder = default_encoder()
        return self.encoder

    def sample_window(
        self, known: Array, mask: NDArray[np.bool_], cond: Conditions, start: int, steps: int, rng: np.random.Generator
    ) -> Array:
        """One window of normalised features; frames where ``mask`` is set are held to ``known``."""
        return self.sample_windows(known[None], mask[None], cond, [start], steps, rng)[0]

    def sample_windows(
        self, known: Array, mask: NDArray[np.bool_], cond: Conditions, starts: list[int], steps: int, rng: np.random.Generator
    ) -> Array:
        """(B, W, D): B windows of the same run sampled in one batch (window b starts at frame ``starts[b]``).

        With a motion basis the denoiser runs on its axes; the known frames come back exactly as given.
        """
        cfg = self.cfg
        basis = self.basis
        known_in = known if basis is None else basis.encode(known.astype(np.float64)).astype(np.float32)
        w, s = cfg.window, cfg.seed_frames
        n = len(starts)
        sched = DDIMScheduler(cfg.train_steps, cfg.schedule)
        sched.set_timesteps(steps)

        def windows(a: Array | None, dim: int) -> Array:
            out = np.zeros((n, w, dim), np.float32)
            if a is not None:
                for b, start in enumerate(starts):
                    part = a[start : start + w]
                    out[b, : len(part)] = part
            return out

        styled = cond.style is not None and cond.gamma < 1.0
        guided = cond.style is not None and cond.gamma != 0.0 and cond.gamma < 1.0
        audio_guided = cfg.audio_guidance > 0 and cond.audio is not None
        # Guided sampling runs every window again per guidance: styled rows first, then the same
        # windows unstyled (style guidance), then styled without the speech (audio guidance).
        copies = 1 + int(guided) + int(audio_guided)
        keep = np.zeros((copies, n, 4), np.float32)
        keep[..., 0] = cond.audio is not None
        keep[..., 1] = cond.text is not None
        keep[0, :, 2] = styled
        if audio_guided:
            keep[-1, :, 0], keep[-1, :, 2] = 0.0, styled
        has_seed = mask[:, :s].all(axis=1)
        keep[..., 3] = has_seed
        style = np.zeros((copies * n, EMBED_DIM), np.float32)
        if cond.style is not None:
            style[:] = cond.style
        seed = np.where(has_seed[:, None, None], known_in[:, :s], 0.0).astype(np.float32)
        inputs = {
            "audio": np.tile(windows(cond.audio, FEATURE_DIM), (copies, 1, 1)),
            "text": np.tile(windows(cond.text, EMBED_DIM), (copies, 1, 1)),
            "seed": np.tile(seed, (copies, 1, 1)),
            "style": style,
            "keep": keep.reshape(copies * n, 4),
        }
        m = mask[..., None].astype(np.float32)
        x = rng.standard_normal((n, w, cfg.motion_dim))
        for t in sched.timesteps:
            inputs["x_t"] = np.tile(x.astype(np.float32), (copies, 1, 1))
            inputs["t"] = np.full((copies * n,), t, dtype=np.int64)
            pred = self.denoise(inputs).astype(np.float64)
            x0 = (1.0 - cond.gamma) * pred[:n] + cond.gamma * pred[n : 2 * n] if guided else pred[:n]
            if audio_guided:
                x0 = x0 + cfg.audio_guidance * (pred[:n] - pred[-n:])
            x0 = np.where(m > 0.5, known_in, x0)
            x = sched.step(x0, int(t), x)
            x = sched.inpaint(x, known_in, m, sched.previous(int(t)), rng)
        x = smooth_in_time(x, cfg.smooth_frames)
        out = x if basis is None else basis.decode(x)
        # Given frames come back exactly. What the sample differs from them there (the smoothing's pull
        # towards the generated side, what the basis cannot hold: a unit's fingers, an odd seed pose)
        # fades out over the frames beside them instead of snapping at their edge.
        residual = np.where(m > 0.5, known - out, 0.0)
        out = out + carry_residual(residual, mask, RESIDUAL_FADE_FRAMES)
        return np.where(m > 0.5, known, out).astype(np.float32)

    def sample_features(
        self, cond: Conditions, n_frames: int, seed_features: Array | None, steps: int, rng: np.random.Generator,
        known: Array | None = None, mask: NDArray[np.bool_] | None = None, progress: Callable[[float], None] | None = None,
    ) -> Array:
        """(S + n_frames, D) normalised features: the seed frames (if any) then ``n_frames`` new ones.

        Windows overlap by ``seed_frames``, each seeded by the one before. ``known`` (n_frames, D) is held
        wherever ``mask`` is set (inpainting); ``progress`` gets the fraction of windows done.
        """
        cfg = self.cfg
        w, s = cfg.window, cfg.seed_frames
        dim = self.feature_dim
        out = np.zeros((0, dim), np.float32) if seed_features is None else seed_features[-s:].astype(np.float32)
        offset = len(out)  # out[offset + i] is frame i of the run
        n_windows = max(1, int(np.ceil(max(0, n_frames - w) / (w - s))) + 1)
        done = 0
        while len(out) - offset < n_frames:
            win_known = np.zeros((w, dim), np.float32)
            win_mask = np.zeros(w, bool)
            n_seed = s if len(out) >= s else 0
            if n_seed:
                win_known[:s], win_mask[:s] = out[-s:], True
            start = len(out) - offset - n_seed  # run frame of the window's first frame (< 0 over seed frames)
            if known is not None and mask is not None:
                t0, t1 = max(start, 0), min(start + w, n_frames)
                if t1 > t0:
                    sl = slice(t0 - start, t1 - start)
                    win_known[sl] = np.where(mask[t0:t1, None], known[t0:t1], win_known[sl])
                    win_mask[sl] |= mask[t0:t1]
            win = self.sample_window(win_known, win_mask, cond.delayed(-start), max(start, 0), steps, rng)
            out = np.concatenate([out, win[n_seed:]])
            done += 1
            if progress is not None:
                progress(min(1.0, done / n_windows))
        return out[: offset + n_frames]

    def generate(
        self, audio_features: NDArray | None = None, words: list[Word] | None = None, style_prompt: str | None = None,
        seed_frames: Motion | None = None, n_frames: int | None = None, steps: int | None = None,
        gamma: float | None = None, seed: int = 0,
    ) -> Motion:
        """Gestures for speech features (``audio.features.audio_features``), timed words and a style prompt.

        ``gamma`` None sets it automatically from the transcript and the prompt (eq. 24); a manual
        gamma lies in [GAMMA_MIN, 1]. ``n_frames`` defaults to the audio's length.
        """
        cfg = self.cfg
        words = list(words or [])
        if n_frames is None:
            if audio_features is None:
                raise ValueError("n_frames is needed without audio")
            n_frames = len(audio_features)
        audio = None if audio_features is None else _fit(normalize(audio_features), n_frames)
        text = frame_text_features(words, n_frames, 30.0, self._text_encoder()) if words else None
        style = None
        report = None
        if style_prompt and style_prompt.strip():
            style = self._text_encoder().embed([style_prompt])[0]
            if gamma is None:
                from gesticulate.style.gamma import auto_gamma

                report = auto_gamma(" ".join(w.text for w in words), style_prompt, self._text_encoder())
                gamma = report.gamma
        gamma = float(np.clip(gamma if gamma is not None else 0.0, GAMMA_MIN, 1.0))
        seed_feats = None
        start_xz = np.zeros(2)
        if seed_frames is not None:
            seed_motion = resample(seed_frames, 30.0)
            raw = motion_to_features(seed_motion)[-cfg.seed_frames :]
            seed_feats = self.normalizer.encode(raw).astype(np.float32)
            start_xz = seed_motion.root_positions[-len(raw), [0, 2]]
        rng = np.random.default_rng(seed)
        feats = self.sample_features(Conditions(audio, text, style, gamma), n_frames, seed_feats, steps or cfg.sample_steps, rng)
        raw = self.normalizer.decode(feats.astype(np.float64))
        meta = {"generator": "diffusion", "style_prompt": style_prompt or "", "gamma": gamma, "steps": steps or cfg.sample_steps,
                "words": [{"text": w.text, "start": w.start, "end": w.end} for w in words]}
        if report is not None:
            meta["inverted_prompt"] = report.inverted_prompt
        motion = features_to_motion(raw, canonical_skeleton(), 30.0, start_xz, meta)
        skip = len(feats) - n_frames
        return motion.slice(skip, len(feats)) if skip else motion


def carry_residual(residual: NDArray, mask: NDArray[np.bool_], frames: int) -> NDArray:
    """(B, T, D): each frame gets the residual of its nearest masked frame, fading linearly to 0 over ``frames``."""
    out = np.zeros_like(residual)
    idx = np.arange(residual.shape[1])
    for b in range(residual.shape[0]):
        if not mask[b].any():
            continue
        nearest = nearest_marked(mask[b])
        weight = np.clip(1.0 - np.abs(idx - nearest) / frames, 0.0, 1.0)
        out[b] = residual[b, nearest] * weight[:, None]
    return out


def nearest_marked(mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """(T,): for every frame the index of the nearest frame where ``mask`` is set (at least one must be)."""
    n = len(mask)
    idx = np.arange(n)
    left = np.maximum.accumulate(np.where(mask, idx, -10 * n))
    right = np.minimum.accumulate(np.where(mask, idx, 10 * n)[::-1])[::-1]
    return np.where(idx - left <= right - idx, left, right)


def smooth_in_time(x: NDArray, sigma: float) -> NDArray:
    """(B, T, D) low-passed along time by a Gaussian of ``sigma`` frames (edges held); ``sigma`` 0 returns ``x``.

    Why: what the denoiser leaves of the noise at its last steps is nearly white in time, and
    real motion has little above a few hertz, so a short kernel removes jitter and keeps the gesture.
    """
    if sigma <= 0:
        return x
    radius = int(np.ceil(3 * sigma))
    taps = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    taps /= taps.sum()
    padded = np.concatenate([np.repeat(x[:, :1], radius, axis=1), x, np.repeat(x[:, -1:], radius, axis=1)], axis=1)
    n = x.shape[1]
    return sum(w * padded[:, k : k + n] for k, w in enumerate(taps))


def pad_front(a: Array, n: int) -> Array:
    return np.concatenate([np.zeros((n, a.shape[1]), a.dtype), a])


def _fit(a: Array, n: int) -> Array:
    if len(a) >= n:
        return a[:n]
    return np.concatenate([a, np.zeros((n - len(a), a.shape[1]), a.dtype)])


@lru_cache(maxsize=2)
def default_generator(model_dir: str = str(DEFAULT_DIR)) -> Generator:
    return Generator.load(Path(model_dir))


def generate(
    audio_features: NDArray | None, words: list[Word] | None, style_prompt: str | None, seed_frames: Motion | None,
    n_frames: int | None, steps: int | None = None, gamma: float | None = None, seed: int = 0,
) -> Motion:
    """The run-time entry point, with the shipped model in ``models/generator``."""
    return default_generator().generate(audio_features, words, style_prompt, seed_frames, n_frames, steps, gamma, seed)
