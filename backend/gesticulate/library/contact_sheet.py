"""A contact sheet of library units: one front-view frame each, with the hands enlarged.

Needs matplotlib (a dev dependency); nothing on the run-time path imports this module.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.motion.motion import Motion
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float64]


def _colour(name: str) -> str:
    if "Thumb" in name:
        return "tab:blue"
    if "Index" in name:
        return "tab:orange"
    if "Hand" in name and not name.endswith("Hand"):
        return "tab:red"
    return "0.25"


PALM = "0.6"


def _segments(skeleton: Skeleton, pos: Array, tips: Array, tip_joints: list[int]) -> list[tuple[Array, Array, str]]:
    """(start, end, colour) per bone in the front view (x, y), fingertips included.

    The bones from the wrist to the knuckles are drawn as palm, so that only the
    phalanges are coloured and a curled finger reads as short.
    """
    hands = {skeleton.index("LeftHand"), skeleton.index("RightHand")}
    out = [(pos[p, :2], pos[j, :2], PALM if p in hands else _colour(skeleton.names[j]))
           for j, p in enumerate(skeleton.parents) if p >= 0]
    out += [(pos[j, :2], tips[i, :2], _colour(skeleton.names[j])) for i, j in enumerate(tip_joints)]
    return out


def frame_positions(motion: Motion, frame: int) -> tuple[Array, Array, list[int]]:
    """Joint positions and end-site (fingertip) positions of one frame."""
    from gesticulate.motion.kinematics import forward_kinematics
    from gesticulate.motion.rotations import quat_rotate

    sk = motion.skeleton
    pos, glob = forward_kinematics(sk, motion.rotations[frame : frame + 1], motion.root_positions[frame : frame + 1])
    joints = sorted(sk.end_sites)
    tips = np.array([pos[0, j] + quat_rotate(glob[0, j], sk.end_sites[j]) for j in joints])
    return pos[0], tips, joints


def _draw(ax, segs: list[tuple[Array, Array, str]], centre: Array, half: float, finger_width: float) -> None:
    for a, b, colour in segs:
        ax.plot([a[0], b[0]], [a[1], b[1]], color=colour, lw=2.0 if colour in ("0.25", PALM) else finger_width,
                solid_capstyle="round")
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def draw_sheet(items: list[tuple[str, Motion]], path: Path, columns: int = 4) -> None:
    """One frame at one third of each motion: the body, and both hands enlarged beside it.

    Front view, as the listener sees the character: its right hand is on the left.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = (len(items) + columns - 1) // columns
    fig = plt.figure(figsize=(columns * 4.2, rows * 3.3), dpi=80)
    grid = fig.add_gridspec(rows, columns, wspace=0.08, hspace=0.25)
    for k, (title, motion) in enumerate(items):
        sk = motion.skeleton
        frame = motion.num_frames // 3
        pos, tips, tip_joints = frame_positions(motion, frame)
        segs = _segments(sk, pos, tips, tip_joints)
        cell = grid[k // columns, k % columns].subgridspec(2, 2, width_ratios=(1.25, 1.0), wspace=0.03, hspace=0.05)
        body = fig.add_subplot(cell[:, 0])
        _draw(body, segs, np.array([pos[0, 0], 100.0]), 95.0, 0.8)
        body.set_title(title, fontsize=8, loc="left")
        for row, side in enumerate(("Right", "Left")):
            points = np.concatenate([
                pos[[j for j, n in enumerate(sk.names) if n.startswith(f"{side}Hand")], :2],
                tips[[i for i, j in enumerate(tip_joints) if sk.names[j].startswith(f"{side}Hand")], :2],
            ])
            lo, hi = points.min(axis=0), points.max(axis=0)
            ax = fig.add_subplot(cell[row, 1])
            _draw(ax, segs, (lo + hi) / 2.0, max(11.0, float(np.max(hi - lo)) / 2.0 + 1.5), 2.2)
            ax.text(0.03, 0.9, f"{side.lower()} hand", transform=ax.transAxes, fontsize=6)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
