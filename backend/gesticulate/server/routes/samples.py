"""``/api/samples``: the real motion capture of the data folder, for the viewer to play."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException

from gesticulate.server.deps import MotionCacheDep, SamplesDep
from gesticulate.server.schemas import errors

router = APIRouter(prefix="/api/samples", tags=["samples"])


@router.get("")
def list_samples(samples: SamplesDep) -> list[dict[str, Any]]:
    """Real takes of the data folder that the viewer can play."""
    return [
        {"id": t.id, "source": t.source, "name": t.name, "style": t.style, "frames": t.frames, "fps": t.fps,
         "duration": round(t.duration, 3)}
        for t in samples.values()
    ]


@router.get("/{sample_id}/motion", responses=errors(404))
def sample_motion(sample_id: str, samples: SamplesDep, cache: MotionCacheDep) -> dict[str, Any]:
    take = samples.get(sample_id)
    if take is None:
        raise HTTPException(404, f"no sample {sample_id!r}")
    return cache.get(take)
