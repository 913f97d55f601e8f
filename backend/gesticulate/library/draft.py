"""A gesture unit before it is numbered, described and stored: a typed motion and its origin."""

from __future__ import annotations

from dataclasses import dataclass

from gesticulate.motion.motion import Motion


@dataclass
class Draft:
    type: str
    motion: Motion
    source: str  # "authored", "labanotation" or "bandai"
    origin: str
    variant: str
    side: str  # "left", "right", "both" or "none": which hands carry the gesture
    asymmetric: bool  # differs from its left-right mirror image, so the library holds both
    mirrored: bool = False
