"""The generator's configuration, saved as JSON beside every checkpoint and ONNX export."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path


@dataclass
class GeneratorConfig:
    # Shapes of the inputs (see representation.py, audio/features.py, text/encoder.py). With a
    # motion basis, ``motion_dim`` is its number of axes: the denoiser works on those.
    motion_dim: int = 48
    # Principal axes of the motion the denoiser works on (MotionBasis; 0 = the 315 normalised
    # features themselves, as the first shipped model). Whitened: every axis unit variance.
    basis_dims: int = 48
    basis_whiten: bool = True
    # Share of the basis fit given to the frames with speech (0: every frame counts once; they are
    # ~5 % of the frames here, so BEAT2's legs and fingers would otherwise barely shape the axes).
    basis_speech_share: float = 0.5
    audio_dim: int = 44
    text_dim: int = 384
    style_dim: int = 384
    # Denoiser size: small enough to train on two CPU cores and sample 60 s in seconds.
    d_model: int = 96
    heads: int = 4
    layers: int = 4
    ff_mult: int = 2
    local_window: int = 15  # frames seen by the local attention (odd: centred)
    paan_pool: int = 10  # N of eq. 19: motion queries are average-pooled over N frames
    paan_dim: int = 64  # channels of the PAAN queries and keys
    style_tokens: int = 6  # keys/values the style MLP makes from the prompt embedding
    dropout: float = 0.1
    # Windows the model sees; runs are tiled by windows that overlap by ``seed_frames``.
    window: int = 120
    seed_frames: int = 10
    # Diffusion.
    train_steps: int = 1000
    schedule: str = "cosine"
    sample_steps: int = 20
    # Gaussian low-pass along time of each sampled window, in frames (0: none); a sampling
    # setting, changeable without retraining (sampler.smooth_in_time).
    smooth_frames: float = 2.0
    # Classifier-free guidance on the speech: x0 + w (x0 - x0 without audio); 0 = off. A sampling
    # setting too: it strengthens what the speech changes in the motion.
    audio_guidance: float = 0.0
    huber_delta: float = 0.3
    # x0 = c_skip(t) x_t + c_out(t) F (Karras et al.'s preconditioning, this sigma_data; 0 = a
    # plain x0 output). The plain output learned to ignore x_t and drew a near-still mean pose
    # whatever the prompt; the skip needs every motion axis within the trunk's reach (basis_dims
    # <= d_model), or the noise on the others passes through it (model card).
    sigma_data: float = 1.0
    # The prompt embedding also shifts the timestep embedding of every block, besides PAAN.
    style_in_time: bool = True
    # Huber loss on frame-to-frame differences as well: x0 predictions otherwise jitter from
    # frame to frame far more than real motion (measured: 6x the wrist acceleration).
    velocity_weight: float = 1.0
    # Classifier-free dropout, each condition independently.
    p_drop_audio: float = 0.2
    p_drop_text: float = 0.2
    p_drop_style: float = 0.25
    # Seed frames already show the style (speed, posture): the more often they are given,
    # the more the model can read the style from them rather than from the prompt.
    p_drop_seed: float = 0.4

    def __post_init__(self) -> None:
        if self.window % self.paan_pool:
            raise ValueError("window must be a multiple of paan_pool")
        if self.d_model % self.heads:
            raise ValueError("d_model must be a multiple of heads")
        if not 0 < self.seed_frames < self.window:
            raise ValueError("seed_frames must lie inside the window")
        if self.basis_dims and self.basis_dims != self.motion_dim:
            raise ValueError("with a motion basis, motion_dim is its number of axes")

    def save(self, path: Path) -> None:
        path.write_text(json.dumps(asdict(self), indent=2) + "\n")

    @classmethod
    def load(cls, path: Path) -> GeneratorConfig:
        doc = json.loads(path.read_text())
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in doc.items() if k in known})
