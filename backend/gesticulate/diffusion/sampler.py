"""Run-time sampling of the generator: numpy + onnxruntime, never torch.

The ``Generator`` owns everything between motion and the denoiser's numbers: ``encode_motion`` /
``decode_motion`` turn motion into normalised features and back, ``sample_windows`` draws a batch
of windows (guidance is the ``GuidedDenoiser`` wrapper, the loop knows nothing of it), and
``sample_features`` tiles a run by windows: each window after the first starts with the last
``cfg.seed_frames`` frames of the one before, given to the model as seed frames and held fixed by
inpainting, so that windows join without a seam. The pipeline is the one caller that makes motion.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.audio.features import FEATURE_DIM
from gesticulate.constants import FPS
from gesticulate.diffusion.config import GeneratorConfig
from gesticulate.diffusion.guidance import Denoise, Guidance, GuidedDenoiser
from gesticulate.diffusion.representation import (
    ROOT_VELOCITY,
    MotionBasis,
    Normalizer,
    features_to_motion,
    joint_channels,
    motion_to_features,
)
from gesticulate.diffusion.scheduler import DDIMScheduler
from gesticulate.motion.filters import carry_residual, smooth_in_time
from gesticulate.motion.motion import Motion, resample
from gesticulate.motion.rotations import quat_to_6d, sixd_to_quat
from gesticulate.paths import MODELS_DIR
from gesticulate.skeleton import canonical_skeleton
from gesticulate.text.encoder import EMBED_DIM
from gesticulate.threads import single_threaded_blas

DEFAULT_DIR = MODELS_DIR / "generator"
# Frames over which the difference between a given frame and the sample there fades out beside it.
RESIDUAL_FADE_FRAMES = 10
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
    basis: MotionBasis | None = None  # the denoiser's axes, where it works on fewer than the features
    _schedulers: dict[int, DDIMScheduler] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if (self.basis is None) != (self.cfg.basis_dims == 0):
            raise ValueError("a generator configured with a motion basis needs one (basis.npz), and one without none")

    @classmethod
    def load(cls, model_dir: Path = DEFAULT_DIR, threads: int = 1) -> Generator:
        """The shipped model on ``threads`` onnxruntime threads; numpy's BLAS goes to one thread (``threads.py``)."""
        single_threaded_blas()
        cfg = GeneratorConfig.load(model_dir / "config.json")
        denoise = onnx_denoiser(model_dir / "denoiser.onnx", threads)
        basis = MotionBasis.load(model_dir / "basis.npz") if cfg.basis_dims else None
        return cls(cfg, Normalizer.load(model_dir / "normalizer.npz"), denoise, basis)

    @property
    def feature_dim(self) -> int:
        """Channels of the normalised features every method here takes and returns."""
        return int(self.normalizer.mean.shape[0])

    # --- motion <-> normalised features -------------------------------------------------------------------------------

    def encode_motion(self, motion: Motion) -> Array:
        """(T, D) normalised features of ``motion`` at the model's frame rate."""
        if abs(motion.fps - FPS) > 1e-6:
            motion = resample(motion, FPS)
        return self.normalizer.encode(motion_to_features(motion)).astype(np.float32)

    def decode_motion(self, features: NDArray, start_xz: NDArray | None = None, meta: dict | None = None) -> Motion:
        """The canonical-skeleton motion of normalised features; the ground-plane path starts at ``start_xz``."""
        raw = self.normalizer.decode(np.asarray(features, np.float64))
        return features_to_motion(raw, canonical_skeleton(), FPS, start_xz, meta)

    def joint_rotation(self, features: NDArray, joint: int) -> NDArray[np.float64]:
        """(T, 4) local quaternions of one joint in normalised features."""
        sl = joint_channels(joint)
        return sixd_to_quat(np.asarray(features, np.float64)[:, sl] * self.normalizer.std[sl] + self.normalizer.mean[sl])

    def with_joint_rotation(self, features: Array, joint: int, quats: NDArray) -> Array:
        """``features`` with one joint's local rotation replaced by ``quats`` (T, 4)."""
        sl = joint_channels(joint)
        out = features.copy()
        out[:, sl] = (quat_to_6d(quats) - self.normalizer.mean[sl]) / self.normalizer.std[sl]
        return out

    def seed_features(self, seed_pose: Motion | None) -> Array:
        """(seed_frames, D): the frames a run starts from: the end of ``seed_pose``, or the mean pose standing still."""
        s = self.cfg.seed_frames
        if seed_pose is None:
            # The mean pose of the training motion, held still: a neutral start any take can leave.
            raw = np.repeat(self.normalizer.mean[None], s, axis=0)
            raw[:, ROOT_VELOCITY] = 0.0
            return self.normalizer.encode(raw).astype(np.float32)
        feats = self.encode_motion(seed_pose)[-s:]
        if len(feats) < s:
            feats = np.concatenate([np.repeat(feats[:1], s - len(feats), axis=0), feats])
        return feats

    # --- sampling ------------------------------------------------------------------------------------------------------

    def scheduler(self, steps: int) -> DDIMScheduler:
        """The DDIM scheduler for ``steps`` sampling steps, built once per generator and step count."""
        if steps not in self._schedulers:
            sched = DDIMScheduler(self.cfg.train_steps, self.cfg.schedule)
            sched.set_timesteps(steps)
            self._schedulers[steps] = sched
        return self._schedulers[steps]

    def sample_window(
        self, known: Array, mask: NDArray[np.bool_], cond: Conditions, start: int, steps: int, rng: np.random.Generator
    ) -> Array:
        """One window of normalised features; where ``mask`` is set ((W,) frames or (W, D) channels) it is held to ``known``."""
        return self.sample_windows(known[None], mask[None], cond, [start], steps, rng)[0]

    def sample_windows(
        self, known: Array, mask: NDArray[np.bool_], cond: Conditions, starts: list[int], steps: int, rng: np.random.Generator
    ) -> Array:
        """(B, W, D): B windows of the same run sampled in one batch (window b starts at frame ``starts[b]``).

        ``mask`` (B, W) holds whole frames to ``known``; (B, W, D) holds single channels (a unit's upper
        body over generated legs). With a motion basis the denoiser runs on its axes: whole frames are
        inpainted there, held channels of other frames are put back in feature space after each
        prediction. The held values come back exactly as given.
        """
        held = mask if mask.ndim == 3 else np.broadcast_to(mask[..., None], known.shape)
        full: NDArray[np.bool_] = np.all(held, axis=-1)
        partial: NDArray[np.bool_] = np.any(held, axis=-1) & ~full
        known_in = self._to_axes(known)
        sched = self.scheduler(steps)
        guidance = Guidance(cond.style is not None, cond.gamma, self.cfg.audio_guidance if cond.audio is not None else 0.0)
        denoiser = GuidedDenoiser(self.denoise, guidance, self._window_conditions(cond, starts, known_in, full, guidance))
        m = full[..., None].astype(np.float32)
        x = rng.standard_normal((len(starts), self.cfg.window, self.cfg.motion_dim))
        for t in sched.timesteps:
            x0 = denoiser(x, int(t))
            if partial.any():
                x0 = self._hold_channels(x0, known, held, partial)
            x0 = np.where(m > 0.5, known_in, x0)
            x = sched.step(x0, int(t), x)
            x = sched.inpaint(x, known_in, m, sched.previous(int(t)), rng)
        return self._from_axes(x, known, held)

    def _hold_channels(
        self, x0: NDArray, known: Array, held: NDArray[np.bool_], partial: NDArray[np.bool_],
    ) -> NDArray[np.float64]:
        """The prediction with the held channels of partly known frames set to ``known`` (through features and back)."""
        if self.basis is None:
            return np.where(held, known, x0)
        out = np.array(x0, dtype=np.float64, copy=True)
        feats = self.basis.decode(out[partial])
        out[partial] = self.basis.encode(np.where(held[partial], known[partial], feats))
        return out

    def _to_axes(self, known: Array) -> Array:
        return known if self.basis is None else self.basis.encode(known.astype(np.float64)).astype(np.float32)

    def _from_axes(self, x: NDArray, known: Array, held: NDArray[np.bool_]) -> Array:
        """Sampled windows back to features: smoothed in time, decoded from the basis, the held values exact."""
        x = smooth_in_time(x, self.cfg.smooth_frames)
        out = x if self.basis is None else self.basis.decode(x)
        # Given frames come back exactly. What the sample differs from them there (the smoothing's pull
        # towards the generated side, what the basis cannot hold: a unit's fingers, an odd seed pose)
        # fades out over the frames beside them instead of snapping at their edge.
        residual = np.where(held, known - out, 0.0)
        out = out + carry_residual(residual, np.any(held, axis=-1), RESIDUAL_FADE_FRAMES)
        return np.where(held, known, out).astype(np.float32)

    def _window_conditions(
        self, cond: Conditions, starts: list[int], known_in: Array, mask: NDArray[np.bool_], guidance: Guidance,
    ) -> dict[str, np.ndarray]:
        """The denoiser's condition inputs for the windows at ``starts``, tiled over the guidance copies."""
        w, s, n = self.cfg.window, self.cfg.seed_frames, len(starts)

        def windows(a: Array | None, dim: int) -> Array:
            out = np.zeros((n, w, dim), np.float32)
            if a is not None:
                for b, start in enumerate(starts):
                    part = a[start : start + w]
                    out[b, : len(part)] = part
            return out

        copies = guidance.copies
        has_seed = np.asarray(mask[:, :s].all(axis=1), dtype=bool)
        seed = np.where(has_seed[:, None, None], known_in[:, :s], 0.0).astype(np.float32)
        style = np.zeros((copies * n, EMBED_DIM), np.float32)
        if cond.style is not None:
            style[:] = cond.style
        return {
            "audio": np.tile(windows(cond.audio, FEATURE_DIM), (copies, 1, 1)),
            "text": np.tile(windows(cond.text, EMBED_DIM), (copies, 1, 1)),
            "seed": np.tile(seed, (copies, 1, 1)),
            "style": style,
            "keep": guidance.keep(cond.audio is not None, cond.text is not None, has_seed),
        }

    def sample_features(
        self, cond: Conditions, n_frames: int, seed_features: Array | None, steps: int, rng: np.random.Generator,
        known: Array | None = None, mask: NDArray[np.bool_] | None = None, progress: Callable[[float], None] | None = None,
    ) -> Array:
        """(n_frames, D) normalised features of a run that starts from ``seed_features`` (if any).

        Windows overlap by ``seed_frames``, each seeded by the one before. ``known`` (n_frames, D) is held
        wherever ``mask`` ((n_frames,) frames or (n_frames, D) channels) is set (inpainting); ``progress``
        gets the fraction of windows done.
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
            win_mask = np.zeros((w, dim), bool)
            n_seed = s if len(out) >= s else 0
            if n_seed:
                win_known[:s], win_mask[:s] = out[-s:], True
            start = len(out) - offset - n_seed  # run frame of the window's first frame (< 0 over seed frames)
            if known is not None and mask is not None:
                t0, t1 = max(start, 0), min(start + w, n_frames)
                if t1 > t0:
                    sl = slice(t0 - start, t1 - start)
                    held = mask[t0:t1] if mask.ndim == 2 else mask[t0:t1, None]
                    win_known[sl] = np.where(held, known[t0:t1], win_known[sl])
                    win_mask[sl] |= held
            win = self.sample_window(win_known, win_mask, cond.delayed(-start), max(start, 0), steps, rng)
            out = np.concatenate([out, win[n_seed:]])
            done += 1
            if progress is not None:
                progress(min(1.0, done / n_windows))
        return out[offset : offset + n_frames]


def pad_front(a: Array, n: int) -> Array:
    return np.concatenate([np.zeros((n, a.shape[1]), a.dtype), a])
