"""Where the repository's shared files, models and the optional data folder live."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
SHARED_DIR = REPO_ROOT / "shared"
MODELS_DIR = REPO_ROOT / "models"
FRONTEND_DIST = REPO_ROOT / "frontend" / "dist"
BUILD_DIR = REPO_ROOT / "build"  # caches, checkpoints and evaluation outputs; never committed
# The one real speech + motion take of the data folder (BEAT2, speaker 2): its .wav, .TextGrid and .npz.
BEAT2_TAKE = "2_scott_0_1_1"


def default_data_root() -> Path:
    """The real motion data beside the checkout, or ``$GESTICULATE_DATA``."""
    env = os.environ.get("GESTICULATE_DATA")
    if env:
        return Path(env)
    return REPO_ROOT.parent / "shared" / "data"


def beat2_take(data_root: Path, suffix: str) -> Path:
    """A file of the BEAT2 take in a data folder, e.g. ``beat2_take(root, ".wav")``."""
    return data_root / "beat2" / f"{BEAT2_TAKE}{suffix}"
