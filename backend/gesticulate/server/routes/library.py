"""``/api/library``: every semantic gesture unit, and each one's motion."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException

from gesticulate.formats.motion_json import motion_to_json
from gesticulate.server.deps import LibraryDep
from gesticulate.server.schemas import errors

router = APIRouter(prefix="/api/library", tags=["library"])


@router.get("")
def library_units(library: LibraryDep) -> list[dict[str, Any]]:
    """Every semantic gesture unit: id, type, description, sentences, keywords, source."""
    if library is None:
        return []
    return [
        {"id": u.id, "type": u.type, "description": u.description, "sentences": list(u.sentences),
         "keywords": list(u.keywords), "source": u.source, "licence": u.licence,
         "duration": round(u.duration, 3), "frames": u.frames, "mirrored": u.mirrored}
        for u in library.units
    ]


@router.get("/{unit_id}", responses=errors(404))
def library_unit_motion(unit_id: str, library: LibraryDep) -> dict[str, Any]:
    """One unit's motion as motion JSON (its text in ``meta``)."""
    if library is None:
        raise HTTPException(404, "no gesture library is installed (models/library)")
    try:
        unit = library.get(unit_id)
    except KeyError:
        raise HTTPException(404, f"no gesture unit {unit_id!r}") from None
    doc = motion_to_json(library.motion(unit.id))
    doc["meta"].update({"id": unit.id, "description": unit.description, "source": unit.source})
    return doc
