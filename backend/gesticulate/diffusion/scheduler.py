"""DDPM noise schedule with DDIM sampling and inpainting, in numpy (the run-time side).

The training loop (torch) reads ``alphas_cumprod`` from here so that both sides share one
schedule. The denoiser predicts the clean sample ``x0``; ``step`` turns that prediction
into the next, less noisy sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def cosine_betas(steps: int, s: float = 0.008, max_beta: float = 0.999) -> Array:
    """Nichol & Dhariwal's cosine schedule: alpha_bar follows cos^2 of the time."""
    t = np.arange(steps + 1, dtype=np.float64) / steps
    f = np.cos((t + s) / (1 + s) * np.pi / 2) ** 2
    return np.clip(1.0 - f[1:] / f[:-1], 0.0, max_beta)


def linear_betas(steps: int, start: float = 1e-4, end: float = 0.02) -> Array:
    # Rescaled so that a shorter chain ends about as noisy as Ho et al.'s 1000 steps.
    scale = 1000.0 / steps
    return np.linspace(start * scale, end * scale, steps, dtype=np.float64)


@dataclass
class DDIMScheduler:
    """``set_timesteps(n)`` picks ``n`` of the training steps; ``step`` moves ``x_t`` to the previous one.

    ``eta = 0`` is deterministic DDIM, ``eta = 1`` matches the DDPM posterior's variance.
    """

    train_steps: int = 1000
    schedule: str = "cosine"
    eta: float = 0.0

    def __post_init__(self) -> None:
        if self.schedule == "cosine":
            betas = cosine_betas(self.train_steps)
        elif self.schedule == "linear":
            betas = linear_betas(self.train_steps)
        else:
            raise ValueError(f"unknown beta schedule {self.schedule!r} (cosine or linear)")
        self.betas = betas
        self.alphas_cumprod = np.cumprod(1.0 - betas)
        self.timesteps = np.arange(self.train_steps - 1, -1, -1, dtype=np.int64)

    def set_timesteps(self, n: int) -> None:
        if not 1 <= n <= self.train_steps:
            raise ValueError(f"steps must be in 1..{self.train_steps}, got {n}")
        # Evenly spaced and always starting from the noisiest step, so that few-step sampling
        # starts from (almost) pure noise as training assumed.
        ts = np.round(np.linspace(self.train_steps - 1, 0, n)).astype(np.int64)
        self.timesteps = np.unique(ts)[::-1].copy()

    def previous(self, t: int) -> int:
        idx = int(np.nonzero(self.timesteps == t)[0][0])
        return int(self.timesteps[idx + 1]) if idx + 1 < len(self.timesteps) else -1

    def alpha_bar(self, t: int) -> float:
        return 1.0 if t < 0 else float(self.alphas_cumprod[t])

    def add_noise(self, x0: NDArray, noise: NDArray, t: int) -> Array:
        """Forward process q(x_t | x_0); ``t = -1`` returns ``x0`` itself."""
        ab = self.alpha_bar(t)
        return np.sqrt(ab) * x0 + np.sqrt(1.0 - ab) * noise

    def step(self, x0_pred: Array, t: int, x_t: Array, rng: np.random.Generator | None = None) -> Array:
        """One DDIM step from ``t`` to the previous chosen timestep, given the predicted clean sample."""
        t_prev = self.previous(t)
        ab, ab_prev = self.alpha_bar(t), self.alpha_bar(t_prev)
        eps = (x_t - np.sqrt(ab) * x0_pred) / np.sqrt(max(1.0 - ab, 1e-12))
        sigma = 0.0
        if self.eta > 0 and t_prev >= 0:
            sigma = self.eta * np.sqrt((1 - ab_prev) / (1 - ab) * (1 - ab / ab_prev))
        direction = np.sqrt(max(1.0 - ab_prev - sigma**2, 0.0)) * eps
        x_prev = np.sqrt(ab_prev) * x0_pred + direction
        if sigma > 0:
            if rng is None:
                raise ValueError("eta > 0 needs a random generator")
            x_prev = x_prev + sigma * rng.standard_normal(x_t.shape)
        return x_prev

    def inpaint(self, x: NDArray, known: NDArray, mask: NDArray, t: int, rng: np.random.Generator) -> Array:
        """Put the known frames back, noised to step ``t`` (``mask`` broadcasts over ``x``; 1 = known).

        At ``t = -1`` (after the last step) they are put back clean.
        """
        noisy = self.add_noise(known, rng.standard_normal(known.shape), t)
        return np.where(mask > 0.5, noisy, x)
