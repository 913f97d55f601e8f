"""Finger poses on the canonical skeleton: a hand shape as flexion angles per joint.

In the canonical rest pose the palms face down (-Y), so bending a finger joint towards
the palm is a rotation about ``bone x palm_normal``; the thumb also opposes by turning
about the hand's long axis. Used for the relaxed hand of sources without fingers and
for authored hand-shape gestures.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from gesticulate.motion.rotations import axis_angle_to_quat, quat_multiply
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float64]

FINGERS = ("Thumb", "Index", "Middle", "Ring", "Pinky")
PALM_NORMAL = np.array([0.0, -1.0, 0.0])


@dataclass(frozen=True)
class HandShape:
    """Flexion per finger joint (degrees, 1..3), sideways spread and thumb opposition."""

    flex: dict[str, tuple[float, float, float]]
    spread: dict[str, float] = field(default_factory=dict)  # degrees, + away from middle
    thumb_opposition: float = 0.0  # degrees the thumb turns under the palm


RELAXED = HandShape(
    flex={
        "Thumb": (10.0, 12.0, 10.0),
        "Index": (18.0, 22.0, 12.0),
        "Middle": (24.0, 28.0, 14.0),
        "Ring": (28.0, 32.0, 16.0),
        "Pinky": (32.0, 34.0, 18.0),
    },
    spread={"Index": 3.0, "Ring": 2.0, "Pinky": 5.0},
    thumb_opposition=25.0,
)


def hand_local_rotations(skeleton: Skeleton, side: str, shape: HandShape) -> dict[int, Array]:
    """Local quaternions for the 15 finger joints of ``side`` ("Left" or "Right")."""
    rest = skeleton.rest_positions()
    sign = 1.0 if side == "Left" else -1.0
    out: dict[int, Array] = {}
    for finger in FINGERS:
        angles = shape.flex.get(finger, (0.0, 0.0, 0.0))
        for k in range(3):
            j = skeleton.index(f"{side}Hand{finger}{k + 1}")
            tip = skeleton.bone_tip(j)
            bone = tip if tip is not None else rest[j] - rest[skeleton.parents[j]]
            axis = np.cross(bone, PALM_NORMAL)
            axis /= np.linalg.norm(axis)
            q = axis_angle_to_quat(axis * np.radians(angles[k]))
            if k == 0:
                spread = shape.spread.get(finger, 0.0)
                toward_pinky = -1.0 if finger in ("Ring", "Pinky") else 1.0
                # Spread turns about the palm normal; +Z side (thumb side) is "forward".
                turn = np.radians(-sign * toward_pinky * spread)
                q = quat_multiply(q, axis_angle_to_quat(np.array([0.0, 1.0, 0.0]) * turn))
                if finger == "Thumb":
                    opp = axis_angle_to_quat(np.array([1.0, 0.0, 0.0]) * np.radians(shape.thumb_opposition))
                    q = quat_multiply(opp, q)
            out[j] = q
    return out


def relaxed_hands(skeleton: Skeleton) -> Array:
    """(J, 4) local rotations: identity everywhere but a relaxed hand on both sides."""
    out = np.zeros((skeleton.num_joints, 4))
    out[:, 3] = 1.0
    for side in ("Left", "Right"):
        out = apply_hand_shape(out, skeleton, side, RELAXED)
    return out


def apply_hand_shape(rotations: Array, skeleton: Skeleton, side: str, shape: HandShape) -> Array:
    """Return ``rotations`` (…, J, 4) with ``side``'s fingers set to ``shape``."""
    out = np.array(rotations, dtype=np.float64, copy=True)
    for j, q in hand_local_rotations(skeleton, side, shape).items():
        out[..., j, :] = q
    return out
