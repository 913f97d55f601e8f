"""Retargeting onto the canonical skeleton through global rotations.

For every mapped target joint ``j`` with source joint ``s``::

    G_target[j] = G_source[s] * C[j]

``C[j]`` is a constant rest-pose correction found once per source rig by
:func:`calibrate`: it turns the target's rest bone direction into the source's bone
direction (so bone directions agree exactly, frame after frame), and fixes the twist
about the bone from a reference pose. Unmapped target joints (fingers a source lacks, an
extra spine joint) keep a fixed local rotation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gesticulate.constants import FPS
from gesticulate.motion.kinematics import forward_kinematics, local_from_global
from gesticulate.motion.motion import Motion, resample
from gesticulate.motion.rotations import (
    matrix_to_quat,
    quat_between,
    quat_conjugate,
    quat_continuous,
    quat_identity,
    quat_multiply,
    quat_rotate,
    quat_to_matrix,
)
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float64]

UP = np.array([0.0, 1.0, 0.0])
FORWARD = np.array([0.0, 0.0, 1.0])


@dataclass
class SourcePose:
    """A source take in the target's world axes (Y up, +Z forward) and units (cm)."""

    skeleton: Skeleton
    fps: float
    positions: Array  # (T, Js, 3) world joint positions
    rotations: Array  # (T, Js, 4) world joint rotations


@dataclass(frozen=True)
class Retargeter:
    """A calibrated mapping from one source rig onto a target skeleton."""

    target: Skeleton
    source: Skeleton
    pairs: tuple[tuple[int, int], ...]  # (target joint, source joint)
    corrections: Array  # (len(pairs), 4)
    unmapped_local: Array  # (Jt, 4) local rotations used where no source joint maps
    scale: float  # target length per source length

    def __call__(self, pose: SourcePose, name: str = "") -> Motion:
        t = pose.rotations.shape[0]
        tgt = np.array([p[0] for p in self.pairs])
        src = np.array([p[1] for p in self.pairs])
        glob = np.empty((t, self.target.num_joints, 4))
        mapped = np.zeros(self.target.num_joints, dtype=bool)
        mapped[tgt] = True
        glob[:, tgt] = quat_multiply(pose.rotations[:, src], self.corrections)
        # Unmapped joints follow their parent with their fixed local rotation.
        for j, p in enumerate(self.target.parents):
            if not mapped[j]:
                parent = glob[:, p] if p >= 0 else quat_identity((t,))
                glob[:, j] = quat_multiply(parent, self.unmapped_local[j])
        local = quat_continuous(local_from_global(self.target, glob), axis=0)
        root_src = self.source_of(0)
        root = pose.positions[:, root_src] * self.scale
        motion = ground_and_centre(Motion(self.target, _snap_fps(pose.fps), root, local, {"name": name}))
        return resample(motion, FPS)

    def source_of(self, target_joint: int) -> int:
        for t, s in self.pairs:
            if t == target_joint:
                return s
        raise KeyError(f"target joint {self.target.names[target_joint]!r} is not mapped")


def _snap_fps(fps: float) -> float:
    """BVH frame times are written rounded (0.0333333): 30.00003 fps is 30 fps."""
    return float(round(fps)) if abs(fps - round(fps)) < 1e-3 * fps else fps


def _primary_child(skeleton: Skeleton, joint: int, keep: set[int]) -> int | None:
    """The first descendant of ``joint`` (depth first) that is in ``keep``."""
    stack = list(reversed(skeleton.children(joint)))
    while stack:
        j = stack.pop()
        if j in keep:
            return j
        stack.extend(reversed(skeleton.children(j)))
    return None


def _rotation_from_axes(primary_from: Array, primary_to: Array, secondary_from: Array, secondary_to: Array) -> Array:
    """Rotation taking ``primary_from`` exactly onto ``primary_to`` and ``secondary_from``
    as close as possible to ``secondary_to`` (both projected off the primary axis)."""

    def frame(p: Array, s: Array) -> Array:
        a = p / np.linalg.norm(p)
        b = s - a * np.dot(a, s)
        n = np.linalg.norm(b)
        if n < 1e-6:
            helper = UP if abs(a[1]) < 0.9 else FORWARD
            b = helper - a * np.dot(a, helper)
            n = np.linalg.norm(b)
        b = b / n
        return np.stack([a, b, np.cross(a, b)], axis=-1)

    m = frame(primary_to, secondary_to) @ frame(primary_from, secondary_from).T
    return matrix_to_quat(m)


def snap_to_axes(q: Array, max_degrees: float) -> Array:
    """Round a rotation to the nearest signed axis permutation when it is close to one.

    Rigs build joint frames from the bone and a fixed secondary axis, so the true
    correction is usually such a permutation; snapping removes the reference pose's
    small twist error.
    """
    m = quat_to_matrix(q)
    snapped = np.zeros((3, 3))
    for col in range(3):
        row = int(np.argmax(np.abs(m[:, col])))
        snapped[row, col] = np.sign(m[row, col])
    if abs(np.linalg.det(snapped) - 1.0) > 1e-6:
        return q
    angle = np.degrees(np.arccos(np.clip((np.trace(snapped.T @ m) - 1.0) / 2.0, -1.0, 1.0)))
    return matrix_to_quat(snapped) if angle <= max_degrees else q


def calibrate(
    target: Skeleton,
    source: Skeleton,
    joint_map: dict[str, str],
    reference: SourcePose,
    reference_frame: int = 0,
    unmapped_local: Array | None = None,
    snap_degrees: float = 0.0,
    twist_from_body: bool = True,
    scale: float | None = None,
) -> Retargeter:
    """Fit the per-joint corrections on one reference pose of the source.

    ``twist_from_body``: the twist about each bone is chosen so that the target joint's
    forward axis (+Z; +Y for bones that point forward) faces the body's forward in the
    reference pose, which must then be a calm standing pose (arms hanging, palms in).
    Without it, the correction is the smallest rotation between the rest directions,
    which is right when the source's rest frames are world-aligned T-pose frames too.
    """
    pairs = tuple((target.index(t), source.index(s)) for t, s in joint_map.items())
    src_of = dict(pairs)
    keep = set(src_of)
    tgt_rest = target.rest_positions()
    pos = reference.positions[reference_frame]
    rot = reference.rotations[reference_frame]

    forward = FORWARD
    if twist_from_body:
        left = _lateral(target, src_of, pos)
        forward = np.cross(left, UP)
        forward /= np.linalg.norm(forward)

    corrections = np.zeros((len(pairs), 4))
    for k, (tj, sj) in enumerate(pairs):
        child = _primary_child(target, tj, keep)
        if child is not None:
            d_t = tgt_rest[child] - tgt_rest[tj]
            d_s = pos[src_of[child]] - pos[sj]
        else:
            d_t, d_s = _leaf_directions(target, source, tj, sj, src_of, tgt_rest, pos, rot)
        if twist_from_body:
            axis_t = UP if abs(d_t[2]) > 0.8 * np.linalg.norm(d_t) else FORWARD
            axis_s = UP if axis_t is UP else forward
            desired = _rotation_from_axes(d_t, d_s, axis_t, axis_s)
        else:
            # Both rest frames are world-aligned: the smallest turn between the bones.
            desired = quat_between(d_t, d_s)
        c = quat_multiply(quat_conjugate(rot[sj]), desired)
        if snap_degrees > 0:
            c = snap_to_axes(c, snap_degrees)
            # Keep the snapped twist but make the bone direction exact again.
            d_local = quat_rotate(quat_conjugate(rot[sj]), d_s)
            c = quat_multiply(quat_between(quat_rotate(c, d_t), d_local), c)
        corrections[k] = c

    if scale is None:
        scale = _leg_length(target, tgt_rest) / _leg_length_source(src_of, target, pos)
    fill = quat_identity((target.num_joints,)) if unmapped_local is None else unmapped_local
    return Retargeter(target, source, pairs, corrections, fill, float(scale))


def _leaf_directions(
    target: Skeleton, source: Skeleton, tj: int, sj: int, src_of: dict[int, int], tgt_rest: Array, pos: Array, rot: Array
) -> tuple[Array, Array]:
    """Bone directions for a mapped joint with no mapped joint below it (head, hand, toe).

    A source End Site says where the bone points. Without one (or where the source joint
    has other, unmapped children such as SMPL-X's jaw and eyes), the bone is taken to
    continue its parent's bone, in the reference pose of both rigs.
    """
    tip_s = source.end_sites.get(sj)
    if not source.children(sj) and tip_s is not None and np.linalg.norm(tip_s) > 1e-6:
        tip_t = target.bone_tip(tj)
        if tip_t is not None and np.linalg.norm(tip_t) > 1e-6:
            return tip_t, quat_rotate(rot[sj], tip_s)
    a = target.parents[tj]
    while a >= 0 and a not in src_of:
        a = target.parents[a]
    if a < 0:
        return UP, UP
    return tgt_rest[tj] - tgt_rest[a], pos[sj] - pos[src_of[a]]


def _lateral(target: Skeleton, src_of: dict[int, int], pos: Array) -> Array:
    for left, right in (("LeftUpLeg", "RightUpLeg"), ("LeftArm", "RightArm"), ("LeftShoulder", "RightShoulder")):
        li, ri = target.index(left), target.index(right)
        if li in src_of and ri in src_of:
            d = pos[src_of[li]] - pos[src_of[ri]]
            d = d - UP * np.dot(d, UP)
            return d / np.linalg.norm(d)
    raise ValueError("the joint map needs a left/right pair of hips, arms or shoulders")


def _leg_length(target: Skeleton, rest: Array) -> float:
    a, b, c = (target.index(n) for n in ("LeftUpLeg", "LeftLeg", "LeftFoot"))
    return float(np.linalg.norm(rest[b] - rest[a]) + np.linalg.norm(rest[c] - rest[b]))


def _leg_length_source(src_of: dict[int, int], target: Skeleton, pos: Array) -> float:
    a, b, c = (src_of[target.index(n)] for n in ("LeftUpLeg", "LeftLeg", "LeftFoot"))
    return float(np.linalg.norm(pos[b] - pos[a]) + np.linalg.norm(pos[c] - pos[b]))


def ground_and_centre(motion: Motion) -> Motion:
    """Put the feet on the floor (y = 0 at the rest toe height) and start at x = z = 0."""
    sk = motion.skeleton
    feet = [sk.index(n) for n in ("LeftFoot", "RightFoot", "LeftToeBase", "RightToeBase")]
    rest_low = float(np.min(sk.rest_positions()[feet, 1]))
    pos, _ = forward_kinematics(sk, motion.rotations, motion.root_positions)
    lowest = np.min(pos[:, feet, 1], axis=1)
    floor = float(np.percentile(lowest, 5))
    root = motion.root_positions.copy()
    root[:, 1] += rest_low - floor
    root[:, [0, 2]] -= root[0, [0, 2]]
    return Motion(sk, motion.fps, root, motion.rotations, dict(motion.meta))


def bone_direction_fidelity(motion: Motion, pose: SourcePose, retargeter: Retargeter) -> float:
    """Mean cosine between target and source global bone directions over mapped bones."""
    src_of = dict(retargeter.pairs)
    keep = set(src_of)
    bones = [(j, c) for j in keep if (c := _primary_child(motion.skeleton, j, keep)) is not None]
    # Side branches (legs from the hips, arms from the chest) count as bones too.
    for j in keep:
        for kid in motion.skeleton.children(j):
            c = kid if kid in keep else _primary_child(motion.skeleton, kid, keep)
            if c is not None and (j, c) not in bones:
                bones.append((j, c))
    pos_t = motion.positions()
    a = np.array([b[0] for b in bones])
    b = np.array([b[1] for b in bones])
    sa = np.array([src_of[j] for j in a])
    sb = np.array([src_of[j] for j in b])
    dt = pos_t[:, b] - pos_t[:, a]
    ds = pose.positions[:, sb] - pose.positions[:, sa]
    cos = np.sum(dt * ds, -1) / np.maximum(np.linalg.norm(dt, axis=-1) * np.linalg.norm(ds, axis=-1), 1e-9)
    return float(np.mean(cos))
