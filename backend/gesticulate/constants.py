"""Facts the backend and the frontend share, read once from ``shared/constants.json``.

The canonical motion runs at one frame rate end to end (import, library, training, sampling,
the JSON the browser plays), and the style strength gamma has one allowed range (eq. 23: below
0 a manual gamma amplifies the style; the automatic gamma of eq. 24 stays within [0, 1]); both
live in the shared file so that the page and the server cannot disagree.
"""

from __future__ import annotations

import json

from gesticulate.paths import SHARED_DIR

_SHARED = json.loads((SHARED_DIR / "constants.json").read_text())

FPS = float(_SHARED["fps"])  # frames per second of every canonical motion
GAMMA_RANGE: tuple[float, float] = (float(_SHARED["gamma_range"][0]), float(_SHARED["gamma_range"][1]))
