"""The character's motion while nobody speaks: the generator's own, in a calm style, with no speech.

Why: the app must never stand in a T-pose, and the real capture the page prefers for its idle
loop lives in the data folder, which a user's server may not have; the generator ships with the
app. Drawn once by ``gesticulate idle`` into ``models/idle/idle.npz`` (deterministic for its
seed) and served as motion JSON at ``/api/idle``; the page keeps its slow drift and loops its
calmest stretch without a seam (``frontend/src/idle.ts``). Looked at: it stands, breathes and
sways, but holds the arms out from the body (hands ~50 cm to the side at hip to chest height,
the generator's mean pose), so the capture comes first where there is one.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gesticulate.constants import FPS
from gesticulate.diffusion.sampler import Conditions, Generator
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import quat_normalize
from gesticulate.paths import MODELS_DIR
from gesticulate.pipeline.compose import generate_around
from gesticulate.pipeline.pauses import settle_pauses
from gesticulate.skeleton import canonical_skeleton
from gesticulate.text.encoder import TextEncoder

IDLE_FILE = MODELS_DIR / "idle" / "idle.npz"


@dataclass(frozen=True)
class IdleConfig:
    style: str = "calm and relaxed"
    seconds: float = 14.0  # the page cuts its calmest 8 s out of this
    seed: int = 0
    steps: int | None = None  # DDIM steps; None: the model's


def make_idle(generator: Generator, encoder: TextEncoder, config: IdleConfig = IdleConfig()) -> Motion:
    """Motion from the generator with the style prompt and no speech, from the neutral stance, settled as a pause."""
    n = round(config.seconds * FPS)
    cond = Conditions(None, None, encoder.embed([config.style])[0], 0.0)
    steps = config.steps or generator.cfg.sample_steps
    features, _ = generate_around(generator, cond, [], n, generator.seed_features(None), steps,
                                  np.random.default_rng(config.seed))
    # Nobody speaks: the motion settles as in a take's pauses, to its slow drift (sway, breath, weight shifts).
    quiet = np.zeros(n, bool)
    features = settle_pauses(features, quiet, quiet, FPS)
    return generator.decode_motion(features, meta={"name": "idle", "style_prompt": config.style, "seed": config.seed})


def save_idle(motion: Motion, path: Path = IDLE_FILE) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, rotations=motion.rotations.astype(np.float16), root=motion.root_positions.astype(np.float32),
                        fps=np.float32(motion.fps))


def load_idle(path: Path = IDLE_FILE) -> Motion:
    with np.load(path) as z:
        rotations = quat_normalize(z["rotations"].astype(np.float64))  # stored as float16: unit again
        return Motion(canonical_skeleton(), float(z["fps"]), z["root"].astype(np.float64), rotations, {"name": "idle"})
