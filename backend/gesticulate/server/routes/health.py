"""``/api/health``: answers at once, also while every worker is busy."""

from __future__ import annotations

from fastapi import APIRouter

from gesticulate import __version__
from gesticulate.server.deps import PoolDep
from gesticulate.server.schemas import Health, QueueState

router = APIRouter(prefix="/api", tags=["health"])


@router.get("/health", response_model=Health)
async def health(pool: PoolDep) -> Health:
    """Runs on the event loop and only reads counters."""
    return Health(status="ok", version=__version__, queue=QueueState(**pool.state()))
