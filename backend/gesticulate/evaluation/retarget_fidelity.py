"""How faithfully the importers carry real takes onto the canonical skeleton."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gesticulate.formats.bvh import read_bvh
from gesticulate.importers.bandai import retargeter_for, source_pose
from gesticulate.importers.catalog import Take, find_takes
from gesticulate.importers.retarget import Retargeter, SourcePose, bone_direction_fidelity
from gesticulate.importers.smplx import load_smplx_npz
from gesticulate.motion.motion import Motion
from gesticulate.paths import BEAT2_TAKE


@dataclass(frozen=True)
class TakeFidelity:
    take: str
    source: str
    frames: int
    mean_cosine: float


def retarget_take(take: Take) -> tuple[Motion, SourcePose, Retargeter]:
    if take.source == "bandai":
        bvh = read_bvh(take.path)
        rt = retargeter_for(bvh)
        pose = source_pose(bvh)
    else:
        pose, rt = load_smplx_npz(take.path)
    motion = rt(pose, name=take.name)
    return motion, pose, rt


def check_all(data_root: Path) -> list[TakeFidelity]:
    out = []
    for take in find_takes(data_root):
        motion, pose, rt = retarget_take(take)
        out.append(TakeFidelity(take.id, take.source, motion.num_frames, bone_direction_fidelity(motion, pose, rt)))
    return out


def report(results: list[TakeFidelity], seconds: float) -> str:
    lines = [f"{'source':8} {'takes':>5} {'mean cos':>9} {'worst cos':>9}  worst take"]
    for source in sorted({r.source for r in results}):
        rs = [r for r in results if r.source == source]
        worst = min(rs, key=lambda r: r.mean_cosine)
        mean = np.mean([r.mean_cosine for r in rs])
        lines.append(f"{source:8} {len(rs):5d} {mean:9.5f} {worst.mean_cosine:9.5f}  {worst.take}")
    worst = min(results, key=lambda r: r.mean_cosine)
    mean = np.mean([r.mean_cosine for r in results])
    lines.append(f"{'all':8} {len(results):5d} {mean:9.5f} {worst.mean_cosine:9.5f}  {worst.take}")
    lines.append(f"({seconds:.1f} s; bone directions over mapped bones, every frame)")
    return "\n".join(lines)


def draw_side_by_side(takes: list[Take], out: Path, frames_per_take: int = 4) -> None:
    """Source (grey) beside retargeted (blue) skeletons, front view, a few frames each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(takes), frames_per_take, figsize=(3.2 * frames_per_take, 3.6 * len(takes)))
    axes = np.atleast_2d(axes)
    for row, take in enumerate(takes):
        motion, pose, rt = retarget_take(take)
        pos_t = motion.positions()
        src_pos = pose.positions.copy()
        src_root = src_pos[0, rt.source_of(0)]
        for col, f in enumerate(np.linspace(0, motion.num_frames - 1, frames_per_take).astype(int)):
            ax = axes[row, col]
            s = (src_pos[f] - src_root) * rt.scale
            s[:, 1] += pos_t[0, 0, 1]
            t = pos_t[f].copy()
            t[:, 0] += 75.0
            for sk, p, colour, width in ((pose.skeleton, s, "0.45", 2.0), (motion.skeleton, t, "tab:blue", 1.6)):
                for j, par in enumerate(sk.parents):
                    hidden = sk.names[par] == "joint_Root" or sk.names[j] in ("jaw", "left_eye", "right_eye")
                    if par >= 0 and not hidden:
                        ax.plot([p[par, 0], p[j, 0]], [p[par, 1], p[j, 1]], color=colour, lw=width)
            ax.set_title(f"{take.name} {take.style}  f{f}", fontsize=8)
            ax.set_aspect("equal", adjustable="box")
            ax.set_xlim(-75, 145)
            ax.set_ylim(-15, 200)
            ax.axis("off")
    fig.suptitle("source rig (grey, left) and canonical skeleton (blue, right), front view", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)


def run(data_root: Path, images: Path | None = None) -> str:
    start = time.perf_counter()
    results = check_all(data_root)
    if not results:
        raise FileNotFoundError(f"no takes under {data_root}")
    text = report(results, time.perf_counter() - start)
    if images is not None:
        by_id = {t.id: t for t in find_takes(data_root)}
        wanted = ["bandai-dataset-1_bye_happy_001", "bandai-dataset-2_wave-both-hands_active_001", f"beat2-{BEAT2_TAKE}"]
        draw_side_by_side([by_id[w] for w in wanted if w in by_id], images / "retarget_front.png")
    return text
