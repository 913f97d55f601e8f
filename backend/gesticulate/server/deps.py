"""The objects routes share, as FastAPI dependencies reading ``app.state`` (set once by ``create_app``).

Routes declare what they need (``store: StoreDep``) instead of closing over it, so each router is
a plain module and a test can build an app with other objects in its state.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import Depends, Request
from starlette.requests import HTTPConnection

from gesticulate.importers.catalog import Take as Sample
from gesticulate.library.store import GestureLibrary
from gesticulate.server.limits import RateLimiter
from gesticulate.server.live_process import LiveHost
from gesticulate.server.samples import MotionCache
from gesticulate.server.settings import Settings
from gesticulate.server.store import TakeStore
from gesticulate.server.worker import TakePool


def get_settings(request: Request) -> Settings:
    settings: Settings = request.app.state.settings
    return settings


def get_store(request: Request) -> TakeStore:
    store: TakeStore = request.app.state.store
    return store


def get_pool(request: Request) -> TakePool:
    pool: TakePool = request.app.state.pool
    return pool


def get_limiter(request: Request) -> RateLimiter:
    limiter: RateLimiter = request.app.state.limiter
    return limiter


def get_samples(request: Request) -> dict[str, Sample]:
    samples: dict[str, Sample] = request.app.state.samples
    return samples


def get_motion_cache(request: Request) -> MotionCache:
    cache: MotionCache = request.app.state.motion_cache
    return cache


def get_library(request: Request) -> GestureLibrary | None:
    library: GestureLibrary | None = request.app.state.library
    return library


def get_idle(request: Request) -> dict[str, Any] | None:
    idle: dict[str, Any] | None = request.app.state.idle
    return idle


# The live WebSocket's: a WebSocket is an HTTPConnection, not a Request.
def get_live(connection: HTTPConnection) -> LiveHost | None:
    live: LiveHost | None = connection.app.state.live
    return live


def get_live_settings(connection: HTTPConnection) -> Settings:
    settings: Settings = connection.app.state.settings
    return settings


def get_live_store(connection: HTTPConnection) -> TakeStore:
    store: TakeStore = connection.app.state.store
    return store


SettingsDep = Annotated[Settings, Depends(get_settings)]
StoreDep = Annotated[TakeStore, Depends(get_store)]
PoolDep = Annotated[TakePool, Depends(get_pool)]
LimiterDep = Annotated[RateLimiter, Depends(get_limiter)]
SamplesDep = Annotated[dict[str, Sample], Depends(get_samples)]
MotionCacheDep = Annotated[MotionCache, Depends(get_motion_cache)]
LibraryDep = Annotated[GestureLibrary | None, Depends(get_library)]
IdleDep = Annotated[dict[str, Any] | None, Depends(get_idle)]
LiveDep = Annotated[LiveHost | None, Depends(get_live)]
LiveSettingsDep = Annotated[Settings, Depends(get_live_settings)]
LiveStoreDep = Annotated[TakeStore, Depends(get_live_store)]
