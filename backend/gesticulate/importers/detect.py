"""One entry point for any motion file: picks the importer from the file's content."""

from __future__ import annotations

from pathlib import Path

from gesticulate.formats.bvh import parse_bvh
from gesticulate.importers.bandai import import_bandai, is_bandai
from gesticulate.importers.named_bvh import import_named_bvh
from gesticulate.importers.smplx import import_smplx_npz
from gesticulate.motion.motion import Motion


def import_bvh_text(text: str, name: str = "upload") -> Motion:
    """Retarget BVH text of any known rig onto the canonical skeleton."""
    bvh = parse_bvh(text, name=name)
    if is_bandai(bvh):
        return import_bandai(bvh=bvh, name=name)
    return import_named_bvh(bvh=bvh)


def import_motion(path: str | Path) -> Motion:
    path = Path(path)
    if path.suffix.lower() == ".npz":
        return import_smplx_npz(path)
    if path.suffix.lower() == ".bvh":
        return import_bvh_text(path.read_text(encoding="utf-8", errors="replace"), name=path.stem)
    raise ValueError(f"{path.name}: expected a .bvh or an SMPL-X .npz file")
