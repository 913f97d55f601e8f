"""Rotation conversions, vectorised over any leading batch shape.

Conventions used everywhere in Gesticulate:
- quaternions are ``(x, y, z, w)`` (scalar last, as three.js and scipy);
- matrices act on column vectors, ``v_world = R @ v_local``;
- an Euler ``order`` such as ``"ZXY"`` means ``R = Rz(a0) @ Rx(a1) @ Ry(a2)``, the
  order in which a BVH ``CHANNELS`` line lists its rotations; angles in radians;
- the 6D representation is the first two columns of the matrix (Zhou et al. 2019).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

_AXIS_INDEX = {"X": 0, "Y": 1, "Z": 2}
_EPS = 1e-12


def _as_float(a: ArrayLike) -> Array:
    return np.asarray(a, dtype=np.float64)


def _unit(v: ArrayLike) -> Array:
    """``v`` scaled to unit length along its last axis (zero vectors stay zero)."""
    v = _as_float(v)
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _EPS)


def quat_normalize(q: ArrayLike) -> Array:
    return _unit(q)


def quat_identity(shape: tuple[int, ...] = ()) -> Array:
    q = np.zeros((*shape, 4))
    q[..., 3] = 1.0
    return q


def quat_conjugate(q: ArrayLike) -> Array:
    q = _as_float(q).copy()
    q[..., :3] *= -1.0
    return q


def quat_multiply(a: ArrayLike, b: ArrayLike) -> Array:
    """Hamilton product ``a * b`` (apply ``b`` first, then ``a``)."""
    a, b = _as_float(a), _as_float(b)
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def quat_rotate(q: ArrayLike, v: ArrayLike) -> Array:
    q, v = _as_float(q), _as_float(v)
    u, w = q[..., :3], q[..., 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_canonical(q: ArrayLike) -> Array:
    """The same rotation with ``w >= 0`` (q and -q are one rotation)."""
    q = _as_float(q)
    return np.where(q[..., 3:4] < 0.0, -q, q)


def quat_angle(q: ArrayLike) -> Array:
    """Rotation angle in radians, in ``[0, pi]``."""
    q = quat_normalize(q)
    return 2.0 * np.arctan2(np.linalg.norm(q[..., :3], axis=-1), np.abs(q[..., 3]))


def quat_to_matrix(q: ArrayLike) -> Array:
    x, y, z, w = np.moveaxis(quat_normalize(q), -1, 0)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    m = np.stack(
        [
            1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),
            2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),
            2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy),
        ],
        axis=-1,
    )
    return m.reshape(*m.shape[:-1], 3, 3)


def matrix_to_quat(m: ArrayLike) -> Array:
    """Shepperd's method: pick the largest of w, x, y, z to divide by, for stability."""
    m = _as_float(m)
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    trace = m00 + m11 + m22
    candidates = np.stack(
        [
            np.stack([1 + m00 - m11 - m22, m01 + m10, m02 + m20, m21 - m12], -1),
            np.stack([m01 + m10, 1 - m00 + m11 - m22, m12 + m21, m02 - m20], -1),
            np.stack([m02 + m20, m12 + m21, 1 - m00 - m11 + m22, m10 - m01], -1),
            np.stack([m21 - m12, m02 - m20, m10 - m01, 1 + trace], -1),
        ],
        axis=-2,
    )
    choice = np.argmax(np.stack([m00, m11, m22, trace], -1), axis=-1)
    q = np.take_along_axis(candidates, choice[..., None, None], axis=-2)[..., 0, :]
    return quat_canonical(quat_normalize(q))


def axis_angle_to_quat(aa: ArrayLike) -> Array:
    aa = _as_float(aa)
    angle = np.linalg.norm(aa, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(half)/angle -> 0.5 as angle -> 0; the Taylor form keeps small angles exact.
    scale = np.where(angle > 1e-8, np.sin(half) / np.maximum(angle, _EPS), 0.5 - angle**2 / 48.0)
    return np.concatenate([aa * scale, np.cos(half)], axis=-1)


def quat_to_axis_angle(q: ArrayLike) -> Array:
    q = quat_canonical(quat_normalize(q))
    sin_half = np.linalg.norm(q[..., :3], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(sin_half, q[..., 3:4])
    scale = np.where(sin_half > 1e-8, angle / np.maximum(sin_half, _EPS), 2.0)
    return q[..., :3] * scale


def axis_angle_to_matrix(aa: ArrayLike) -> Array:
    return quat_to_matrix(axis_angle_to_quat(aa))


def _check_order(order: str) -> tuple[int, int, int]:
    order = order.upper()
    if len(order) != 3 or set(order) != {"X", "Y", "Z"}:
        raise ValueError(f"Euler order must be a permutation of XYZ, got {order!r}")
    i, j, k = (_AXIS_INDEX[c] for c in order)
    return i, j, k


def _axis_matrix(axis: int, angle: Array) -> Array:
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros((*angle.shape, 3, 3))
    a, b = [(1, 2), (2, 0), (0, 1)][axis]
    m[..., axis, axis] = 1.0
    m[..., a, a] = c
    m[..., b, b] = c
    m[..., a, b] = -s
    m[..., b, a] = s
    return m


def euler_to_matrix(angles: ArrayLike, order: str) -> Array:
    angles = _as_float(angles)
    i, j, k = _check_order(order)
    return (
        _axis_matrix(i, angles[..., 0])
        @ _axis_matrix(j, angles[..., 1])
        @ _axis_matrix(k, angles[..., 2])
    )


def matrix_to_euler(m: ArrayLike, order: str) -> Array:
    """Inverse of :func:`euler_to_matrix` for the six Tait-Bryan orders.

    The middle angle is in ``[-pi/2, pi/2]``; at gimbal lock the last angle is set to 0.
    """
    m = _as_float(m)
    i, j, k = _check_order(order)
    sign = 1.0 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
    sin_b = np.clip(sign * m[..., i, k], -1.0, 1.0)
    b = np.arcsin(sin_b)
    a = np.arctan2(-sign * m[..., j, k], m[..., k, k])
    c = np.arctan2(-sign * m[..., i, j], m[..., i, i])
    locked = np.abs(sin_b) > 1.0 - 1e-9
    if np.any(locked):
        # Only a0 + c (or a0 - c) is defined: put it all in a0.
        a_locked = np.arctan2(sign * m[..., k, j], m[..., j, j])
        a = np.where(locked, a_locked, a)
        c = np.where(locked, 0.0, c)
    return np.stack([a, b, c], axis=-1)


def quat_to_euler(q: ArrayLike, order: str) -> Array:
    return matrix_to_euler(quat_to_matrix(q), order)


def matrix_to_6d(m: ArrayLike) -> Array:
    m = _as_float(m)
    return np.concatenate([m[..., :, 0], m[..., :, 1]], axis=-1)


def sixd_to_matrix(d6: ArrayLike) -> Array:
    """Gram-Schmidt on the two stored columns; any 6-vector of independent halves works."""
    d6 = _as_float(d6)
    a1, a2 = d6[..., :3], d6[..., 3:]
    b1 = _unit(a1)
    b2 = _unit(a2 - np.sum(b1 * a2, axis=-1, keepdims=True) * b1)
    b3 = np.cross(b1, b2)
    return np.stack([b1, b2, b3], axis=-1)


def quat_to_6d(q: ArrayLike) -> Array:
    return matrix_to_6d(quat_to_matrix(q))


def sixd_to_quat(d6: ArrayLike) -> Array:
    return matrix_to_quat(sixd_to_matrix(d6))


def quat_slerp(a: ArrayLike, b: ArrayLike, t: ArrayLike) -> Array:
    """Shortest-arc spherical interpolation; ``t`` broadcasts against ``a[..., 0]``."""
    a, b = quat_normalize(a), quat_normalize(b)
    t = _as_float(t)[..., None]
    dot = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(dot < 0.0, -b, b)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_theta = np.sin(theta)
    near = sin_theta < 1e-6
    safe = np.where(near, 1.0, sin_theta)
    wa = np.where(near, 1.0 - t, np.sin((1.0 - t) * theta) / safe)
    wb = np.where(near, t, np.sin(t * theta) / safe)
    return quat_normalize(wa * a + wb * b)


def quat_between(u: ArrayLike, v: ArrayLike) -> Array:
    """The smallest rotation taking direction ``u`` onto direction ``v``."""
    u = _unit(u)
    v = _unit(v)
    dot = np.sum(u * v, axis=-1, keepdims=True)
    axis = np.cross(u, v)
    q = np.concatenate([axis, 1.0 + dot], axis=-1)
    # Opposite directions: any axis perpendicular to u, turned by pi.
    opposite = (dot[..., 0] < -1.0 + 1e-9)
    if np.any(opposite):
        helper = np.where(np.abs(u[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        perp = np.cross(u, helper)
        perp /= np.maximum(np.linalg.norm(perp, axis=-1, keepdims=True), _EPS)
        q = np.where(opposite[..., None], np.concatenate([perp, np.zeros_like(dot)], -1), q)
    return quat_normalize(q)


def quat_continuous(q: ArrayLike, axis: int = 0) -> Array:
    """Flip signs along ``axis`` (time) so neighbouring quaternions lie in one hemisphere."""
    q = np.moveaxis(_as_float(q), axis, 0)
    dots = np.sum(q[1:] * q[:-1], axis=-1, keepdims=True)
    # Flipping frame t flips its dot with t+1, so the flips accumulate as a product.
    signs = np.cumprod(np.where(dots < 0.0, -1.0, 1.0), axis=0)
    out = np.concatenate([q[:1], q[1:] * signs], axis=0)
    return np.moveaxis(out, 0, axis)


def quat_heading(q: ArrayLike) -> Array:
    """The twist of ``q`` about the vertical (Y) axis: its heading, without lean or tilt."""
    q = _as_float(q)
    twist = np.zeros_like(q)
    twist[..., 1], twist[..., 3] = q[..., 1], q[..., 3]
    norm = np.linalg.norm(twist, axis=-1, keepdims=True)
    return np.where(norm > 1e-9, twist / np.maximum(norm, 1e-12), quat_identity(q.shape[:-1]))
