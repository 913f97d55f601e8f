"""A keyed unit's held poses kept, but not frozen: where a key pose holds, its arms and head take a share of
what the generator draws there.

Units keyed from hand shapes or Labanotation scores stand still where their poses hold and where their eased
moves end: 32-37 % of their frames turn no joint faster than 5 degrees a second, for up to 4 s at a time;
captured units do so in 1 % of theirs. So on those frames the generator draws the arms, hands and head freely
(inpainting leaves those channels open; the fingers and the spine stay the unit's) and the unit's pose turns by
a share of what the drawn joints turned since the stretch began, softly capped: the hands stay where the
gesture put them, and drift and beat with the speech as the motion around them does. An arm whose hand touches
the other hand or the head, neck or chest holds still (a turn would part palms held together). The moves stay
as keyed: drawing those by the generator was measured worse (the README's units paragraph). All of it is frame
by frame, given the drawn frames before, so a streamed part of a unit gets what the whole unit does.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from gesticulate.blending.clips import Clip
from gesticulate.diffusion.representation import feature_dim, joint_channels
from gesticulate.diffusion.sampler import Generator
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import axis_angle_to_quat, quat_angle, quat_conjugate, quat_multiply, quat_to_axis_angle
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float32]

# The joints a held pose lets move. Not the fingers (a hand shape is the meaning) and not the spine (its lean
# over the generated hips is set by ``pipeline.compose.keep_torso_lean``).
HOLD_JOINTS = ("Neck", "Head", "LeftShoulder", "RightShoulder", "LeftArm", "RightArm", "LeftForeArm", "RightForeArm",
               "LeftHand", "RightHand")
ARM_JOINTS = ("Shoulder", "Arm", "ForeArm", "Hand")  # of one side, after "Left" or "Right"
CONTACT_JOINTS = ("Head", "Neck", "Spine2")  # what a wrist may touch, besides the other wrist


@dataclass(frozen=True)
class HoldConfig:
    # A unit's frames count as held where its fastest joint here turns slower than ``slow_deg_s`` (a keyed hold, the
    # ends of an eased move; captured units: 1 % of their frames) and not at all above ``moving_deg_s``.
    slow_deg_s: float = 5.0
    moving_deg_s: float = 25.0
    min_frames: int = 10  # shorter held stretches are left as they are
    ramp_frames: int = 8  # the share rises from 0 and falls back to 0 over this many frames at a stretch's ends
    share: float = 0.45  # of the generator's turn since the stretch began, where it holds fully
    # An arm whose wrist is this near the other wrist, the head, the neck or the chest in the keyed pose holds still
    # (palms together, a hand at the chin: contact the turn would break), and moves fully from ``free_cm`` on.
    contact_cm: float = 4.0
    free_cm: float = 15.0


DEFAULT_HOLDS = HoldConfig()
# Soft cap (tanh) of a held joint's turn away from the keyed pose: the pose must stay the gesture's.
MAX_TURN_DEG = 5.0


def hold_joints(skeleton: Skeleton) -> list[int]:
    return [skeleton.index(n) for n in HOLD_JOINTS]


def hold_channels(skeleton: Skeleton) -> NDArray[np.bool_]:
    """(D,): the feature channels left to the generator while a pose holds (``clips.known_frames``)."""
    mask = np.zeros(feature_dim(skeleton), bool)
    for j in hold_joints(skeleton):
        mask[joint_channels(j)] = True
    return mask


def hold_weights(motion: Motion, span: tuple[int, int], config: HoldConfig = DEFAULT_HOLDS) -> Array:
    """(T, len(HOLD_JOINTS)) the share of the drawn motion's turn each frame and held joint of a unit takes, in
    [0, ``config.share``]: 0 where the unit moves, and for an arm where its wrist touches the body or the other hand.

    ``motion`` the unit; ``span`` the frames that may hold (the clip's core: its cross-faded ends must show the
    unit itself).
    """
    sk = motion.skeleton
    r = np.asarray(motion.rotations, np.float64)[:, hold_joints(sk)]
    n = len(r)
    w = np.zeros(n, np.float64)
    lo, hi = max(span[0], 0), min(span[1], n)
    if hi - lo < config.min_frames:
        return np.zeros((n, len(HOLD_JOINTS)), np.float32)
    step = np.degrees(quat_angle(quat_multiply(quat_conjugate(r[:-1]), r[1:]))).max(axis=1) * motion.fps
    speed = np.maximum(np.concatenate([step[:1], step]), np.concatenate([step, step[-1:]]))  # either side of a frame
    calm = np.clip((config.moving_deg_s - speed) / (config.moving_deg_s - config.slow_deg_s), 0.0, 1.0)
    calm[:lo] = 0.0
    calm[hi:] = 0.0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (calm > 0).astype(np.int8), [0]])))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        m = b - a
        if m < config.min_frames:
            continue
        ramp = min(config.ramp_frames, m // 2)
        k = np.arange(m, dtype=np.float64)
        rise = np.clip(np.minimum(k + 1, m - k) / (ramp + 1), 0.0, 1.0)
        w[a:b] = calm[a:b] * rise * rise * (3.0 - 2.0 * rise)  # smoothstep: no kink where a stretch begins or ends
    # The calm measure itself changes with the unit's speed; smoothed so that the share never steps.
    kernel = np.hanning(2 * config.ramp_frames + 3)[1:-1]
    w = np.convolve(w, kernel / kernel.sum(), mode="same") * (w > 0) * config.share
    if not w.any():  # most captured units: no contact to look for
        return np.zeros((n, len(HOLD_JOINTS)), np.float32)
    out = np.repeat(w[:, None], len(HOLD_JOINTS), axis=1)
    pos = motion.positions()
    for side, other in (("Left", "Right"), ("Right", "Left")):
        wrist = pos[:, sk.index(f"{side}Hand")]
        near = [pos[:, sk.index(f"{other}Hand")], *(pos[:, sk.index(j)] for j in CONTACT_JOINTS)]
        d = np.min([np.linalg.norm(wrist - q, axis=-1) for q in near], axis=0)
        free = np.clip((d - config.contact_cm) / (config.free_cm - config.contact_cm), 0.0, 1.0)
        for j in ARM_JOINTS:
            out[:, HOLD_JOINTS.index(f"{side}{j}")] *= free * free * (3.0 - 2.0 * free)
    return out.astype(np.float32)


def enliven_holds(generator: Generator, drawn: Array, clips: list[Clip], skeleton: Skeleton) -> tuple[Array, list[Clip]]:
    """The timeline and the clips with each held pose turned by a share of the drawn motion's turn away from it.

    ``drawn`` (T, D) is what the generator drew (the held joints free where a pose holds); frames of a clip not
    yet drawn (a streamed part) are left as they are.
    """
    out = drawn  # copied before the first change: most clips hold nothing, and a stream asks once per seam
    done: list[Clip] = []
    cap = np.radians(MAX_TURN_DEG)
    channels = np.flatnonzero(hold_channels(skeleton))
    for c in clips:
        idx = c.holding
        idx = idx[c.start + idx < len(drawn)]
        if c.hold is None or not len(idx):
            done.append(c)
            continue
        feats = c.features.copy()
        # Each held stretch counts the drawn turn from its first frame (where its share is smallest).
        first = idx[np.diff(idx, prepend=-2) > 1]
        run_start = first[np.searchsorted(first, idx, side="right") - 1]
        for col, j in enumerate(hold_joints(skeleton)):
            share = c.hold[idx, col].astype(np.float64)[:, None]
            held = generator.joint_rotation(feats[idx], j)
            drawn_j = generator.joint_rotation(drawn[c.start + idx], j)
            ref = generator.joint_rotation(drawn[c.start + run_start], j)
            turn = quat_to_axis_angle(quat_multiply(quat_conjugate(ref), drawn_j))
            angle = np.linalg.norm(turn, axis=-1, keepdims=True)
            soft = cap * np.tanh(share * angle / cap)
            moved = quat_multiply(held, axis_angle_to_quat(turn / np.maximum(angle, 1e-9) * soft))
            feats[idx] = generator.with_joint_rotation(feats[idx], j, moved)
        if out is drawn:
            out = drawn.copy()
        out[np.ix_(c.start + idx, channels)] = feats[np.ix_(idx, channels)]
        done.append(replace(c, features=feats))
    return out, done
