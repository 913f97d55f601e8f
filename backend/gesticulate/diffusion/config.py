"""The generator's configuration, saved as JSON beside every checkpoint and ONNX export."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path


@dataclass
class GeneratorConfig:
    # Shapes of the inputs (see representation.py, audio/features.py, text/encoder.py).
    motion_dim: int = 315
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
    huber_delta: float = 0.3
    # x0 = c_skip(t) x_t + c_out(t) F (Karras et al.'s preconditioning, this sigma_data; 0 =
    # the plain x0 output of the shipped model). Tried for issue #5 and not shipped: it fixed
    # the plain output's blindness to x_t at low noise, but the 96-channel trunk cannot reach
    # 219 of the 315 motion directions, so their noise passed through the skip (model card).
    sigma_data: float = 0.0
    # The prompt embedding also shifts the timestep embedding of every block, besides PAAN.
    style_in_time: bool = False
    # Huber loss on frame-to-frame differences as well: x0 predictions otherwise jitter from
    # frame to frame far more than real motion (measured: 6x the wrist acceleration).
    velocity_weight: float = 1.0
    # Classifier-free dropout, each condition independently.
    p_drop_audio: float = 0.2
    p_drop_text: float = 0.2
    p_drop_style: float = 0.25
    # Seed frames already show the style (speed, posture): the more often they are given,
    # the more the model can read the style from them rather than from the prompt.
    p_drop_seed: float = 0.1

    def __post_init__(self) -> None:
        if self.window % self.paan_pool:
            raise ValueError("window must be a multiple of paan_pool")
        if self.d_model % self.heads:
            raise ValueError("d_model must be a multiple of heads")
        if not 0 < self.seed_frames < self.window:
            raise ValueError("seed_frames must lie inside the window")

    def save(self, path: Path) -> None:
        path.write_text(json.dumps(asdict(self), indent=2) + "\n")

    @classmethod
    def load(cls, path: Path) -> GeneratorConfig:
        doc = json.loads(path.read_text())
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in doc.items() if k in known})
