"""Posing the canonical skeleton from world-space targets, and timing poses into motions.

An arm is posed by where its wrist should be (an analytic two-bone solve with an elbow
swivel towards a pole), or by the world directions of its two segments (Labanotation).
The hand's world frame is given by the direction its fingers point and the direction its
palm faces. Key poses become a :class:`Motion` by easing (smoothstep) slerps between
them, so velocity is zero at every key and nothing jumps.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from gesticulate.constants import FPS
from gesticulate.motion.hands import RELAXED, HandShape, hand_local_rotations
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import (
    axis_angle_to_quat,
    matrix_to_quat,
    quat_angle,
    quat_conjugate,
    quat_continuous,
    quat_identity,
    quat_multiply,
    quat_normalize,
    quat_slerp,
)
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float64]

UP = np.array([0.0, 1.0, 0.0])
FORWARD = np.array([0.0, 0.0, 1.0])
REST_PALM = np.array([0.0, -1.0, 0.0])
SIDES = ("Left", "Right")


def side_sign(side: str) -> float:
    """+1 for the character's left (+X), -1 for the right."""
    return 1.0 if side == "Left" else -1.0


def unit(v: Array) -> Array:
    v = np.asarray(v, dtype=np.float64)
    return v / max(float(np.linalg.norm(v)), 1e-12)


def orthogonal_part(v: Array, axis: Array) -> Array:
    return v - axis * float(np.dot(v, axis))


def rotation_mapping(a_from: Array, a_to: Array, b_from: Array, b_to: Array) -> Array:
    """The rotation taking ``a_from`` onto ``a_to`` exactly and ``b_from`` as near ``b_to``
    as possible (both seen perpendicular to their ``a``)."""

    def frame(a: Array, b: Array) -> Array:
        a = unit(a)
        b = orthogonal_part(np.asarray(b, dtype=np.float64), a)
        if np.linalg.norm(b) < 1e-6:
            helper = UP if abs(a[1]) < 0.9 else FORWARD
            b = orthogonal_part(helper, a)
        b = unit(b)
        return np.stack([a, b, np.cross(a, b)], axis=-1)

    return matrix_to_quat(frame(a_to, b_to) @ frame(a_from, b_from).T)


def twist_about(q: Array, axis: Array) -> Array:
    """The twist part of ``q`` about ``axis`` (``q = swing * twist``)."""
    proj = axis * float(np.dot(q[:3], axis))
    t = np.array([*proj, q[3]])
    n = np.linalg.norm(t)
    return quat_identity() if n < 1e-9 else t / n


@dataclass(frozen=True)
class ArmTarget:
    """Where one arm goes: either a wrist point, or the two segment directions.

    ``pole`` is the world direction the elbow swivels towards (default: down, out, back).
    ``finger_dir`` and ``palm`` set the hand's world frame; ``None`` lets the hand follow
    the forearm with the palm turned towards the body's midline.
    """

    wrist: tuple[float, float, float] | None = None
    upper_dir: tuple[float, float, float] | None = None
    fore_dir: tuple[float, float, float] | None = None
    finger_dir: tuple[float, float, float] | None = None
    palm: tuple[float, float, float] | None = None
    shape: HandShape = RELAXED
    pole: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class KeyPose:
    """A whole-body key pose: per-arm targets, a head turn (axis-angle, radians) and a shrug
    (radians the collarbones lift; the arms keep their world directions)."""

    arms: dict[str, ArmTarget] = field(default_factory=dict)
    head: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shrug: float = 0.0


class Poser:
    """Turns :class:`KeyPose` into local rotations on one skeleton."""

    def __init__(self, skeleton: Skeleton) -> None:
        self.skeleton = skeleton
        self.rest = skeleton.rest_positions()
        self.joint = {n: i for i, n in enumerate(skeleton.names)}
        self.upper_len = float(np.linalg.norm(skeleton.offsets[self.joint["LeftForeArm"]]))
        self.fore_len = float(np.linalg.norm(skeleton.offsets[self.joint["LeftHand"]]))

    def shoulder(self, side: str) -> Array:
        return self.rest[self.joint[f"{side}Arm"]]

    def natural_rest(self, side: str) -> ArmTarget:
        """Arm hanging along the body, elbow a little bent, palm towards the thigh."""
        s = side_sign(side)
        sh = self.shoulder(side)
        return ArmTarget(wrist=(float(sh[0] + 3.0 * s), float(sh[1] - 51.0), float(sh[2] + 6.0)), palm=(-s, 0.0, 0.15))

    def _pole(self, side: str, target: ArmTarget) -> Array:
        return unit(np.array(target.pole) if target.pole is not None else np.array([0.35 * side_sign(side), -1.0, -0.45]))

    def arm_directions(self, side: str, target: ArmTarget) -> tuple[Array, Array, Array]:
        """World directions of the upper arm and forearm, and the elbow's bend axis."""
        pole = self._pole(side, target)
        if target.upper_dir is not None and target.fore_dir is not None:
            u = unit(np.array(target.upper_dir))
            f = unit(np.array(target.fore_dir))
            away = orthogonal_part(pole, u)
        else:
            if target.wrist is None:
                raise ValueError("an arm target needs a wrist point or both segment directions")
            d = np.array(target.wrist) - self.shoulder(side)
            l1, l2 = self.upper_len, self.fore_len
            dist = float(np.clip(np.linalg.norm(d), abs(l1 - l2) + 1e-3, (l1 + l2) * 0.999))
            dhat = unit(d)
            nhat = orthogonal_part(pole, dhat)
            if np.linalg.norm(nhat) < 1e-6:
                nhat = orthogonal_part(-FORWARD, dhat)
            nhat = unit(nhat)
            cos_a = (l1 * l1 + dist * dist - l2 * l2) / (2 * l1 * dist)
            a = float(np.arccos(np.clip(cos_a, -1.0, 1.0)))
            elbow = l1 * (np.cos(a) * dhat + np.sin(a) * nhat)
            u = unit(elbow)
            f = unit(dhat * dist - elbow)
            away = nhat
        # The forearm bends away from the elbow's pole side; near straight arms the pole
        # still fixes the hinge, so the upper arm's twist never jumps.
        bend = np.cross(u, f)
        if np.linalg.norm(bend) < 0.05:
            bend = np.cross(u, -orthogonal_part(away, u))
        if np.linalg.norm(bend) < 1e-6:
            bend = np.cross(u, FORWARD if abs(u[2]) < 0.9 else UP)
        return u, f, unit(bend)

    def arm_globals(self, side: str, target: ArmTarget) -> tuple[Array, Array, Array]:
        """World rotations of the arm, forearm and hand."""
        s = side_sign(side)
        rest_dir = np.array([s, 0.0, 0.0])
        # Elbow flexion from the T-pose swings the forearm forward (+Z): its rest hinge axis.
        rest_hinge = unit(np.cross(rest_dir, FORWARD))
        u, f, bend = self.arm_directions(side, target)
        g_upper = rotation_mapping(rest_dir, u, rest_hinge, bend)
        g_fore = rotation_mapping(rest_dir, f, rest_hinge, bend)
        fingers = unit(np.array(target.finger_dir)) if target.finger_dir is not None else f
        palm = np.array(target.palm if target.palm is not None else (-s, -0.4, 0.0), dtype=np.float64)
        if np.linalg.norm(orthogonal_part(unit(palm), fingers)) < 0.2:
            palm = palm + np.array([0.0, -1.0, 0.3])
        g_hand = rotation_mapping(rest_dir, fingers, REST_PALM, palm)
        # The forearm carries the wrist's roll (pronation), the wrist only bends.
        local_hand = quat_multiply(quat_conjugate(g_fore), g_hand)
        roll = twist_about(local_hand, rest_dir)
        g_fore = quat_multiply(g_fore, roll)
        return g_upper, g_fore, g_hand

    def rotations(self, pose: KeyPose) -> Array:
        """(J, 4) local rotations for a key pose; unposed arms take the natural rest."""
        sk = self.skeleton
        local = quat_identity((sk.num_joints,))
        for side in SIDES:
            target = pose.arms.get(side) or self.natural_rest(side)
            g_upper, g_fore, g_hand = self.arm_globals(side, target)
            collar = axis_angle_to_quat(np.array([0.0, 0.0, side_sign(side) * pose.shrug]))
            local[self.joint[f"{side}Shoulder"]] = collar
            local[self.joint[f"{side}Arm"]] = quat_multiply(quat_conjugate(collar), g_upper)
            local[self.joint[f"{side}ForeArm"]] = quat_multiply(quat_conjugate(g_upper), g_fore)
            local[self.joint[f"{side}Hand"]] = quat_multiply(quat_conjugate(g_fore), g_hand)
            for j, q in hand_local_rotations(sk, side, target.shape).items():
                local[j] = q
        # The neck takes part of the head's turn, as people move both.
        local[self.joint["Neck"]] = axis_angle_to_quat(np.array(pose.head) * 0.4)
        local[self.joint["Head"]] = axis_angle_to_quat(np.array(pose.head) * 0.6)
        return local


def ease(s: Array) -> Array:
    """Smoothstep: zero velocity at both ends."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


# Peak step of a smoothstep is 1.5x its mean: a key-to-key move of angle A over n frames
# peaks at 1.5 A / n per frame. Moves are stretched to keep that under this (degrees).
MAX_DESIGN_STEP_DEG = 9.0


def min_move_seconds(a: Array, b: Array, fps: float, max_step_deg: float = MAX_DESIGN_STEP_DEG) -> float:
    """The shortest time a smoothstep move from local rotations ``a`` to ``b`` may take."""
    angle = float(np.degrees(np.max(quat_angle(quat_multiply(quat_conjugate(a), b)))))
    return 1.5 * angle / max_step_deg / fps


@dataclass(frozen=True)
class Key:
    """Reach ``rotations`` at ``time`` seconds, moving from the previous key over ``move`` s."""

    time: float
    rotations: Array
    move: float


def keys_to_motion(skeleton: Skeleton, keys: list[Key], fps: float = FPS, meta: dict | None = None) -> Motion:
    """Eased slerps between keys; the pose holds between one key's arrival and the next move."""
    end = keys[-1].time
    n = round(end * fps) + 1
    t = np.arange(n) / fps
    rot = np.empty((n, skeleton.num_joints, 4))
    rot[:] = keys[0].rotations
    for prev, key in itertools.pairwise(keys):
        start = key.time - key.move
        s = ease((t - start) / max(key.move, 1e-9))
        sel = t >= start - 1e-9
        q = quat_slerp(np.broadcast_to(prev.rotations, rot[sel].shape), np.broadcast_to(key.rotations, rot[sel].shape),
                       np.broadcast_to(s[sel][:, None], rot[sel].shape[:-1]))
        rot[sel] = q
    root = np.broadcast_to(skeleton.offsets[0], (n, 3)).copy()
    return Motion(skeleton, fps, root, quat_continuous(quat_normalize(rot), axis=0), dict(meta or {}))


def schedule(poser: Poser, poses: list[tuple[float, float, KeyPose]], fps: float = FPS, meta: dict | None = None,
             lead: float = 0.25) -> Motion:
    """``(start, duration, pose)`` moves from the natural rest, back to rest at the end.

    Each move starts no earlier than the previous one ends and lasts at least as long as
    :func:`min_move_seconds` asks, so the score's timing is kept where it is physically
    possible and stretched where it is not.
    """
    rest = poser.rotations(KeyPose())
    keys = [Key(0.0, rest, 0.0)]
    cursor = lead
    for start, duration, pose in poses:
        rot = poser.rotations(pose)
        begin = max(start + lead, cursor)
        move = max(duration, min_move_seconds(keys[-1].rotations, rot, fps), 1.0 / fps)
        keys.append(Key(begin + move, rot, move))
        cursor = begin + move
    move = max(0.5, min_move_seconds(keys[-1].rotations, rest, fps))
    keys.append(Key(cursor + 0.15 + move, rest, move))
    keys.append(Key(keys[-1].time + lead, rest, lead))
    return keys_to_motion(poser.skeleton, keys, fps, meta)
