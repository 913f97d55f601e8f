"""Where the repository's shared files, models and the optional data folder live."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
SHARED_DIR = REPO_ROOT / "shared"
MODELS_DIR = REPO_ROOT / "models"
FRONTEND_DIST = REPO_ROOT / "frontend" / "dist"


def default_data_root() -> Path:
    """The real motion data beside the checkout, or ``$GESTICULATE_DATA``."""
    env = os.environ.get("GESTICULATE_DATA")
    if env:
        return Path(env)
    return REPO_ROOT.parent / "shared" / "data"
