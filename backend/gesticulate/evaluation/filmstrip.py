"""Filmstrips: stick figures of motions over the same stretch of time, one row each, the speech's loudness under them.

How a viewer judges motion is by looking at it; a filmstrip puts capture and generated motion (or
two versions of a pipeline) side by side on one time axis so that a difference in rhythm, reach
or stiffness shows at a glance. Front view, as the listener sees the character. Needs matplotlib
(a dev dependency); nothing on the run-time path imports this module.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.motion.motion import Motion

Array = NDArray[np.float64]
BODY = "0.25"
HANDS = ("tab:red", "tab:blue")  # the character's right, left


def _bones(motion: Motion) -> list[tuple[int, int, str]]:
    sk = motion.skeleton
    right = set(sk.subtree(sk.index("RightShoulder")))
    left = set(sk.subtree(sk.index("LeftShoulder")))
    return [(p, j, HANDS[0] if j in right else HANDS[1] if j in left else BODY) for j, p in enumerate(sk.parents) if p >= 0]


def draw_filmstrip(
    rows: list[tuple[str, Motion]], path: Path, start_s: float, seconds: float, panels: int = 16,
    loudness: tuple[Array, float] | None = None, marks: list[tuple[float, float, str]] | None = None,
    loudness_label: str = "speech loudness (log energy) and retrieved units",
) -> None:
    """``panels`` evenly spaced frames from ``start_s`` over ``seconds`` for each motion, in rows.

    ``loudness`` (per-frame values, their frame rate) draws a strip under the figures; ``marks``
    ((start, end, label) in seconds) shade spans on it, e.g. where retrieved units play.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    times = start_s + np.arange(panels) * seconds / panels
    n_rows = len(rows) + (loudness is not None)
    # A panel is 110 cm wide and 125 cm tall at equal aspect: rows of 1.5 in hold it without blank bands.
    fig = plt.figure(figsize=(panels * 1.1, 1.5 * len(rows) + (0.8 if loudness is not None else 0.0)), dpi=90)
    grid = fig.add_gridspec(n_rows, panels, hspace=0.15, wspace=0.0,
                            height_ratios=[1.0] * len(rows) + ([0.45] if loudness is not None else []))
    for r, (title, motion) in enumerate(rows):
        pos = motion.positions()
        bones = _bones(motion)
        frames = np.clip(np.round(times * motion.fps).astype(int), 0, motion.num_frames - 1)
        centre = pos[frames, 0, 0].mean()
        for k, f in enumerate(frames):
            ax = fig.add_subplot(grid[r, k])
            if k == 0:  # the row's name beside its first panel (lines of it: the caller's newlines)
                ax.text(-0.08, 0.5, title, transform=ax.transAxes, fontsize=8, rotation=90, va="center", ha="right")
            for p, j, colour in bones:
                # Front view: the character's right (-x) is on the viewer's left, so x is mirrored.
                ax.plot([-pos[f, p, 0], -pos[f, j, 0]], [pos[f, p, 1], pos[f, j, 1]], color=colour,
                        lw=1.6 if colour == BODY else 1.2, solid_capstyle="round")
            ax.set_xlim(-centre - 55, -centre + 55)
            ax.set_ylim(60, 185)
            ax.set_aspect("equal")
            ax.axis("off")
            if r == 0:
                ax.set_title(f"{times[k]:.1f} s", fontsize=7)
    if loudness is not None:
        values, rate = loudness
        ax = fig.add_subplot(grid[-1, :])
        t = np.arange(len(values)) / rate
        inside = (t >= start_s) & (t <= start_s + seconds)
        ax.fill_between(t[inside], values[inside].min(), values[inside], color="0.6")
        end = start_s + seconds
        for a, b, label in marks or []:
            if b < start_s or a > end:
                continue
            ax.axvspan(max(a, start_s), min(b, end), color="tab:green", alpha=0.25)
            ax.text(max(a, start_s), values[inside].max(), label, fontsize=7, va="top")
        ax.set_xlim(start_s - 0.5 * seconds / panels, start_s + seconds - 0.5 * seconds / panels)
        ax.set_yticks([])
        ax.set_xlabel(loudness_label, fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
