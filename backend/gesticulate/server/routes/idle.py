"""``/api/idle``: the character's motion while nobody speaks (``pipeline/idle.py``), as motion JSON."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException

from gesticulate.server.deps import IdleDep
from gesticulate.server.schemas import errors

router = APIRouter(prefix="/api", tags=["idle"])


@router.get("/idle", responses=errors(404))
def idle_motion(idle: IdleDep) -> dict[str, Any]:
    """The generator's calm motion with no speech; the page loops its calmest stretch."""
    if idle is None:
        raise HTTPException(404, "no idle motion is installed (models/idle/idle.npz: `gesticulate idle` draws it)")
    return idle
