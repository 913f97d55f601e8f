"""Finding importable takes in a data folder (the layout of ``../shared/data``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gesticulate.constants import FPS
from gesticulate.importers.bandai import import_bandai, parse_take_name
from gesticulate.importers.smplx import import_smplx_npz
from gesticulate.motion.motion import Motion


@dataclass(frozen=True)
class Take:
    id: str
    source: str
    name: str
    style: str
    path: Path
    frames: int
    fps: float

    @property
    def duration(self) -> float:
        return self.frames / self.fps if self.fps > 0 else 0.0

    def load(self) -> Motion:
        if self.source == "bandai":
            return import_bandai(self.path)
        return import_smplx_npz(self.path)


def _bvh_header(path: Path) -> tuple[int, float]:
    """Frame count and rate from the MOTION header, without parsing the frames."""
    frames, fps = 0, FPS
    with path.open(encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("Frames:"):
                frames = int(line.split()[1])
            elif line.startswith("Frame Time:"):
                fps = round(1.0 / float(line.split()[2]), 3)
                break
    return frames, fps


def find_takes(data_root: Path) -> list[Take]:
    """Every Bandai BVH and SMPL-X npz under ``data_root``; empty when it is missing."""
    takes: list[Take] = []
    bandai = data_root / "bandai"
    for path in sorted(bandai.glob("dataset-*/data/*.bvh")) if bandai.is_dir() else []:
        info = parse_take_name(path.stem)
        frames, fps = _bvh_header(path)
        name, style = info.get("content", path.stem), info.get("style", "")
        takes.append(Take(f"bandai-{path.stem}", "bandai", name, style, path, frames, fps))
    beat2 = data_root / "beat2"
    for path in sorted(beat2.glob("*.npz")) if beat2.is_dir() else []:
        with np.load(path, mmap_mode="r") as data:
            frames = int(data["poses"].shape[0]) if "poses" in data else 0
            fps = float(data["mocap_frame_rate"]) if "mocap_frame_rate" in data else FPS
        takes.append(Take(f"beat2-{path.stem}", "beat2", path.stem, "speech", path, frames, fps))
    return takes
