"""BVH motion files: a reader for any skeleton, a writer for any :class:`Skeleton`.

Reader: any channel order, 3 or 6 (or any subset of) channels per joint, ``End Site``
blocks, CRLF or LF line ends, tabs or spaces. Position channels give the joint's
translation directly (they replace its OFFSET, which is how Bandai's files are written).
Anything else raises :class:`BvhError`; every number in a parsed file, and its frame rate, is finite.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.motion.kinematics import global_rotations
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import (
    axis_angle_to_quat,
    quat_continuous,
    quat_multiply,
    quat_rotate,
    quat_to_euler,
)
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float64]

_ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
_POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
_KNOWN_CHANNELS = frozenset(_ROTATION_CHANNELS + _POSITION_CHANNELS)
# Real rigs nest a few dozen joints deep; the bound keeps the recursive reader and writer off Python's stack limit.
MAX_DEPTH = 256


class BvhError(ValueError):
    """The text is not a BVH file this reader understands; the message says where."""


@dataclass
class Bvh:
    """A parsed BVH file: its skeleton, each joint's channels and the raw frame values."""

    skeleton: Skeleton
    channels: tuple[tuple[str, ...], ...]
    frame_time: float
    values: Array  # (T, total channels), rotations in degrees

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def num_frames(self) -> int:
        return int(self.values.shape[0])

    def _columns(self) -> list[dict[str, int]]:
        cols: list[dict[str, int]] = []
        start = 0
        for chans in self.channels:
            cols.append({c: start + i for i, c in enumerate(chans)})
            start += len(chans)
        return cols

    def local_rotations(self) -> Array:
        """(T, J, 4) local quaternions from each joint's rotation channels, in their order."""
        t, j = self.num_frames, self.skeleton.num_joints
        out = np.zeros((t, j, 4))
        out[..., 3] = 1.0
        for joint, cols in enumerate(self._columns()):
            # Compose the joint's rotation channels in the order they are listed.
            for c in (c for c in self.channels[joint] if c in _ROTATION_CHANNELS):
                axis = np.zeros((t, 3))
                # Angles are taken modulo a turn first: a damaged file's 1e200 degrees would overflow.
                axis[:, "XYZ".index(c[0])] = np.radians(np.remainder(self.values[:, cols[c]] + 180.0, 360.0) - 180.0)
                out[:, joint] = quat_multiply(out[:, joint], axis_angle_to_quat(axis))
        return quat_continuous(out, axis=0)

    def translations(self) -> Array:
        """(T, J, 3) each joint's translation in its parent frame (OFFSET or position channels)."""
        t = self.num_frames
        out = np.broadcast_to(self.skeleton.offsets, (t, *self.skeleton.offsets.shape)).copy()
        for joint, cols in enumerate(self._columns()):
            for axis, c in enumerate(_POSITION_CHANNELS):
                if c in cols:
                    out[:, joint, axis] = self.values[:, cols[c]]
        return out

    def global_transforms(self) -> tuple[Array, Array]:
        """World positions (T, J, 3) and rotations (T, J, 4), honouring every channel."""
        local = self.local_rotations()
        trans = self.translations()
        glob = global_rotations(self.skeleton, local)
        pos = np.empty_like(trans)
        for j, p in enumerate(self.skeleton.parents):
            pos[:, j] = trans[:, j] if p < 0 else pos[:, p] + quat_rotate(glob[:, p], trans[:, j])
        return pos, glob

    def to_motion(self) -> Motion:
        """A :class:`Motion` on this file's own skeleton (root translation + rotations)."""
        return Motion(self.skeleton, self.fps, self.translations()[:, 0], self.local_rotations())


def _tokens(text: str) -> list[tuple[str, int]]:
    out: list[tuple[str, int]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        out.extend((tok, lineno) for tok in line.split())
    return out


def _split_motion(text: str) -> tuple[str, str]:
    """The HIERARCHY text and what follows the ``MOTION`` line (a line scan: a regex here is quadratic on blank lines)."""
    lines = text.splitlines(keepends=True)
    for i, line in enumerate(lines):
        if line.strip() == "MOTION":
            return "".join(lines[:i]), "".join(lines[i + 1 :])
    raise BvhError("no MOTION section")


class _HierarchyParser:
    """The HIERARCHY section, token by token: joints, offsets, channels and end sites, with line numbers in errors."""

    def __init__(self, head: str) -> None:
        self.toks = _tokens(head)
        self.pos = 0
        self.names: list[str] = []
        self.parents: list[int] = []
        self.offsets: list[list[float]] = []
        self.channels: list[tuple[str, ...]] = []
        self.ends: dict[int, Array] = {}

    def parse(self) -> None:
        self.take("HIERARCHY")
        self.joint(-1, 0)
        if self.pos != len(self.toks):
            raise BvhError(f"line {self.toks[self.pos][1]}: only one ROOT is supported, found more after it")

    def take(self, expected: str | None = None) -> tuple[str, int]:
        if self.pos >= len(self.toks):
            raise BvhError(f"unexpected end of HIERARCHY{'' if expected is None else f', expected {expected}'}")
        tok, line = self.toks[self.pos]
        self.pos += 1
        if expected is not None and tok.upper() != expected.upper():
            raise BvhError(f"line {line}: expected {expected!r}, found {tok!r}")
        return tok, line

    def number(self) -> float:
        tok, line = self.take()
        try:
            value = float(tok)
        except ValueError:
            raise BvhError(f"line {line}: expected a number, found {tok!r}") from None
        if not np.isfinite(value):
            raise BvhError(f"line {line}: offset is not finite")
        return value

    def offset(self) -> list[float]:
        self.take("OFFSET")
        return [self.number(), self.number(), self.number()]

    def joint(self, parent: int, depth: int) -> None:
        tok, line = self.take()
        if tok.upper() not in ("ROOT", "JOINT"):
            raise BvhError(f"line {line}: expected ROOT or JOINT, found {tok!r}")
        if depth > MAX_DEPTH:
            raise BvhError(f"line {line}: joints are nested more than {MAX_DEPTH} deep")
        jname, line = self.take()
        if jname in self.names:
            raise BvhError(f"line {line}: joint {jname!r} appears twice")
        index = len(self.names)
        self.names.append(jname)
        self.parents.append(parent)
        self.take("{")
        self.offsets.append(self.offset())
        self.channels.append(self.joint_channels())
        while True:
            if self.pos >= len(self.toks):
                raise BvhError(f"joint {jname!r} is not closed")
            tok, line = self.toks[self.pos]
            if tok == "}":
                self.take()
                return
            if tok.upper() == "JOINT":
                self.joint(index, depth + 1)
            elif tok.upper() == "END":
                self.take()
                self.take("Site")
                self.take("{")
                self.ends[index] = np.array(self.offset())
                self.take("}")
            else:
                raise BvhError(f"line {line}: unexpected {tok!r} in joint {jname!r}")

    def joint_channels(self) -> tuple[str, ...]:
        if self.pos >= len(self.toks) or self.toks[self.pos][0].upper() != "CHANNELS":
            return ()
        self.take()
        count_tok, line = self.take()
        # Matched, not converted: int() refuses '²' (which str.isdigit() accepts) and numbers of 4300+ digits.
        if not re.fullmatch("0*[0-6]", count_tok):
            raise BvhError(f"line {line}: bad channel count {count_tok!r}")
        chans = tuple(self.take()[0] for _ in range(int(count_tok)))
        unknown = [c for c in chans if c not in _KNOWN_CHANNELS]
        if unknown or len(set(chans)) != len(chans):
            raise BvhError(f"line {line}: bad channels {chans}")
        return chans


def _parse_frames(motion: str, n_channels: int) -> tuple[float, Array]:
    """The MOTION section: the frame time and the (frames, channels) values."""
    body = motion.split()
    try:
        if body[0].rstrip(":").upper() != "FRAMES" or body[2].upper() != "FRAME" or body[3].rstrip(":").upper() != "TIME":
            raise BvhError("MOTION must start with 'Frames:' and 'Frame Time:'")
        n_frames = int(body[1])
        frame_time = float(body[4])
    except (IndexError, ValueError):
        raise BvhError("MOTION must start with 'Frames: N' and 'Frame Time: T'") from None
    # A subnormal frame time is positive, yet its frame rate is infinite.
    if n_frames < 0 or not (frame_time > 0 and np.isfinite(frame_time) and np.isfinite(1.0 / frame_time)):
        raise BvhError("frame count must be >= 0 and frame time > 0")
    # Without channels no value bounds the frame count; each frame is still a line (an empty one).
    if n_channels == 0 and n_frames > len(motion.splitlines()):
        raise BvhError(f"expected {n_frames} frames, the file ends early")
    numbers = body[5:]
    if len(numbers) < n_frames * n_channels:
        raise BvhError(f"expected {n_frames} frames of {n_channels} values, the file ends early")
    try:
        values = np.array(numbers[: n_frames * n_channels], dtype=np.float64).reshape(n_frames, n_channels)
    except ValueError:
        raise BvhError("MOTION holds something that is not a number") from None
    if not np.all(np.isfinite(values)):
        raise BvhError("MOTION holds values that are not finite")
    return frame_time, values


def parse_bvh(text: str, name: str = "bvh") -> Bvh:
    """Parse BVH text; raises :class:`BvhError` with a line number on malformed input."""
    head, motion = _split_motion(text)
    hierarchy = _HierarchyParser(head)
    hierarchy.parse()
    frame_time, values = _parse_frames(motion, sum(len(c) for c in hierarchy.channels))
    skeleton = Skeleton(tuple(hierarchy.names), tuple(hierarchy.parents), np.array(hierarchy.offsets, dtype=np.float64),
                        hierarchy.ends, name=name)
    return Bvh(skeleton, tuple(hierarchy.channels), frame_time, values)


def read_bvh(path: str | Path) -> Bvh:
    path = Path(path)
    return parse_bvh(path.read_text(encoding="utf-8", errors="replace"), name=path.stem)


def format_bvh(motion: Motion, rotation_order: str = "ZXY", precision: int = 6) -> str:
    """BVH text for a motion: 6 channels on the root, 3 rotation channels elsewhere."""
    sk = motion.skeleton
    order = rotation_order.upper()
    rot_channels = " ".join(f"{a}rotation" for a in order)
    lines = ["HIERARCHY"]

    def fmt(v: Array) -> str:
        return " ".join(f"{x:.{precision}f}" for x in v)

    def write(joint: int, depth: int) -> None:
        pad = "\t" * depth
        kind = "ROOT" if sk.parents[joint] < 0 else "JOINT"
        lines.append(f"{pad}{kind} {sk.names[joint]}")
        lines.append(f"{pad}{{")
        # The root's position channels carry its world position. Its OFFSET is written as
        # zero because readers disagree on it: three.js adds the channels to it, Blender
        # and bvhio replace it; with zero all of them place the hips the same.
        offset = np.zeros(3) if sk.parents[joint] < 0 else sk.offsets[joint]
        lines.append(f"{pad}\tOFFSET {fmt(offset)}")
        if sk.parents[joint] < 0:
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition {rot_channels}")
        else:
            lines.append(f"{pad}\tCHANNELS 3 {rot_channels}")
        kids = sk.children(joint)
        for kid in kids:
            write(kid, depth + 1)
        if not kids:
            tip = sk.end_sites.get(joint, np.zeros(3))
            lines.extend([f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET {fmt(tip)}", f"{pad}\t}}"])
        lines.append(f"{pad}}}")

    write(0, 0)
    # Channels are written in depth-first order, which is the order joints appear above.
    dfs = _depth_first(sk)
    euler = np.degrees(quat_to_euler(motion.rotations[:, dfs], order))
    frame_values = np.concatenate([motion.root_positions, euler.reshape(motion.num_frames, 3 * sk.num_joints)], axis=1)
    lines += ["MOTION", f"Frames: {motion.num_frames}", f"Frame Time: {1.0 / motion.fps:.8f}"]
    lines += [fmt(row) for row in frame_values]
    return "\n".join(lines) + "\n"


def _depth_first(sk: Skeleton) -> list[int]:
    order: list[int] = []

    def visit(j: int) -> None:
        order.append(j)
        for kid in sk.children(j):
            visit(kid)

    visit(0)
    return order


def write_bvh(path: str | Path, motion: Motion, rotation_order: str = "ZXY") -> None:
    Path(path).write_text(format_bvh(motion, rotation_order))
