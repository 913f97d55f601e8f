"""Bandai Namco conversational takes as library units, trimmed to the gesture itself.

A take starts and ends standing still; the gesture is where the upper body moves. Joint
speed (relative to the hips, so drifting on the spot does not count) is smoothed, and
frames faster than a fraction of the take's peak speed are the gesture; a short margin of
stillness is kept on both sides so the unit starts and ends at rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.importers.bandai import JOINT_MAP
from gesticulate.importers.catalog import Take, find_takes
from gesticulate.library.draft import Draft
from gesticulate.library.quality import rotation_steps
from gesticulate.motion.motion import Motion

Array = NDArray[np.float64]

CONTENT_TYPES = {
    "bow": "BOW", "bye": "BYE", "byebye": "BYE_BYE", "guide": "GUIDE", "respond": "RESPOND", "call": "CALL",
    "wave-left-hand": "WAVE_LEFT_HAND", "wave-right-hand": "WAVE_RIGHT_HAND", "wave-both-hands": "WAVE_BOTH_HANDS",
    "raise-up-left-hand": "RAISE_LEFT_HAND", "raise-up-right-hand": "RAISE_RIGHT_HAND",
    "raise-up-both-hands": "RAISE_BOTH_HANDS",
}
_UPPER_BODY = ("Spine2", "Neck", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand")


@dataclass(frozen=True)
class TrimConfig:
    threshold: float = 0.1  # fraction of the take's peak speed that counts as moving
    margin_s: float = 0.2  # stillness kept before and after
    smooth_frames: int = 5
    min_seconds: float = 1.0


def conversational_takes(data_root: Path) -> list[Take]:
    return [t for t in find_takes(data_root) if t.source == "bandai" and t.name in CONTENT_TYPES]


def upper_body_speed(motion: Motion, smooth_frames: int = 5) -> Array:
    """(T,) cm per frame: the fastest upper-body joint relative to the hips, smoothed."""
    sk = motion.skeleton
    pos = motion.positions()
    idx = [sk.index(n) for n in _UPPER_BODY]
    rel = pos[:, idx] - pos[:, :1]
    step = np.linalg.norm(np.diff(rel, axis=0), axis=-1).max(axis=1)
    speed = np.concatenate([step[:1], step])
    kernel = np.ones(smooth_frames) / smooth_frames
    return np.convolve(np.pad(speed, smooth_frames // 2, mode="edge"), kernel, mode="valid")[: len(speed)]


def trim_window(speed: Array, fps: float, cfg: TrimConfig = TrimConfig()) -> tuple[int, int]:
    """``[start, stop)`` frames of the gesture, margins included."""
    moving = np.flatnonzero(speed > cfg.threshold * float(np.max(speed)))
    if moving.size == 0:
        return 0, len(speed)
    margin = round(cfg.margin_s * fps)
    start = max(0, int(moving[0]) - margin)
    stop = min(len(speed), int(moving[-1]) + 1 + margin)
    shortfall = round(cfg.min_seconds * fps) - (stop - start)
    if shortfall > 0:
        start = max(0, start - shortfall // 2 - 1)
        stop = min(len(speed), stop + shortfall // 2 + 1)
    return start, stop


def gesturing_side(motion: Motion) -> str:
    """Which hand does the gesture: the one whose wrist travels clearly further."""
    sk = motion.skeleton
    pos = motion.positions()
    chest = pos[:, sk.index("Spine2")]
    travel = {}
    for side in ("Left", "Right"):
        wrist = pos[:, sk.index(f"{side}Hand")] - chest
        travel[side] = float(np.sum(np.linalg.norm(np.diff(wrist, axis=0), axis=-1)))
    if travel["Left"] > 1.8 * travel["Right"]:
        return "left"
    if travel["Right"] > 1.8 * travel["Left"]:
        return "right"
    return "both"


def mapped_steps(motion: Motion) -> Array:
    """Per-frame rotation steps of the joints the Bandai capture drives (the flip statistic)."""
    idx = [motion.skeleton.index(n) for n in JOINT_MAP]
    return rotation_steps(motion.rotations[:, idx]).ravel()


def bandai_drafts(data_root: Path, cfg: TrimConfig = TrimConfig()) -> list[Draft]:
    out = []
    for take in conversational_takes(data_root):
        full = take.load()
        start, stop = trim_window(upper_body_speed(full, cfg.smooth_frames), full.fps, cfg)
        motion = full.slice(start, stop)
        motion.root_positions[:, [0, 2]] -= motion.root_positions[0, [0, 2]]
        kind = CONTENT_TYPES[take.name]
        if "both" in take.name:
            side = "both"
        elif "left" in take.name:
            side = "left"
        elif "right" in take.name:
            side = "right"
        else:
            side = gesturing_side(motion)
        number = take.path.stem.rsplit("_", 1)[-1]
        variant = f"style {take.style}, take {number}, frames {start}-{stop} of {full.num_frames}"
        # One-handed takes are mirrored; two-handed ones are symmetric by intent, and a
        # capture's small asymmetries do not make a new gesture.
        out.append(Draft(kind, motion, "bandai", f"bandai/{take.path.parent.parent.name}/{take.path.name}", variant, side,
                         asymmetric=side in ("left", "right")))
    return out
