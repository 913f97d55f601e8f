"""``/api/import/bvh``: any supported rig's BVH, retargeted to the canonical skeleton for the viewer."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi import APIRouter, HTTPException, UploadFile

from gesticulate.formats.bvh import BvhError
from gesticulate.formats.motion_json import motion_to_json
from gesticulate.importers.detect import import_bvh_text
from gesticulate.server.schemas import errors

MAX_BVH_BYTES = 32 * 1024 * 1024
router = APIRouter(prefix="/api/import", tags=["imports"])


@router.post("/bvh", responses=errors(400, 413, 422))
async def import_bvh(file: UploadFile) -> dict[str, Any]:
    """Retarget an uploaded BVH (canonical, Mixamo, BEAT, MOCCA or Bandai rig)."""
    data = await file.read(MAX_BVH_BYTES + 1)
    if len(data) > MAX_BVH_BYTES:
        raise HTTPException(413, f"BVH files are limited to {MAX_BVH_BYTES // (1024 * 1024)} MB")
    if not data.strip():
        raise HTTPException(400, "the file is empty")
    name = Path(file.filename or "upload").stem[:80]
    try:
        motion = import_bvh_text(data.decode("utf-8", errors="replace"), name=name)
    except BvhError as err:
        raise HTTPException(422, f"not a readable BVH file: {err}") from None
    except ValueError as err:
        raise HTTPException(422, str(err)) from None
    if motion.num_frames == 0:
        raise HTTPException(422, "the BVH file has no frames")
    return motion_to_json(motion)
