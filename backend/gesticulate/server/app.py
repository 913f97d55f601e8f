"""FastAPI application: the motion viewer's API, the takes API and the built frontend."""

from __future__ import annotations

import logging
import os
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.cors import CORSMiddleware
from fastapi.responses import HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.datastructures import MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from gesticulate import __version__
from gesticulate.formats.motion_json import motion_to_json
from gesticulate.importers.catalog import find_takes
from gesticulate.library.store import load_library
from gesticulate.pipeline.idle import load_idle
from gesticulate.server.limits import RateLimiter
from gesticulate.server.live_process import LiveHost
from gesticulate.server.models import ModelLoadError
from gesticulate.server.routes import ROUTERS
from gesticulate.server.routes import live as live_route
from gesticulate.server.samples import MotionCache
from gesticulate.server.settings import Settings
from gesticulate.server.store import TakeStore
from gesticulate.server.synth_process import start_all
from gesticulate.server.worker import TakePool

__all__ = ["ModelLoadError", "Settings", "create_app"]

log = logging.getLogger("gesticulate.server")


class NoSniff:
    """Every answer says `X-Content-Type-Options: nosniff`, so a browser never runs a file as another type."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_header(message: Message) -> None:
            if message["type"] == "http.response.start":
                MutableHeaders(scope=message).setdefault("X-Content-Type-Options", "nosniff")
            await send(message)

        await self.app(scope, receive, send_with_header)


class CountedLifespan:
    """Starts the pool on the first lifespan entry and stops pool and store on the last exit.

    Counted: a test client may run the lifespan of an app already running; only the last exit stops it.
    """

    def __init__(self, pool: TakePool, store: TakeStore, live: LiveHost | None = None, preload: bool = False) -> None:
        self._pool, self._store, self._live, self._preload, self._entered = pool, store, live, preload, 0

    @asynccontextmanager
    async def __call__(self, _: FastAPI) -> AsyncIterator[None]:
        self._entered += 1
        if self._entered == 1:
            self._pool.start()
            if self._live is not None and self._preload:
                self._live.start()
        try:
            yield
        finally:
            self._entered -= 1
            if self._entered == 0:
                if self._live is not None:
                    self._live.close()
                self._pool.stop()
                self._store.close()


def create_app(settings: Settings | None = None) -> FastAPI:
    """The app; starts the worker processes first and waits for their models (`ModelLoadError` names a bad file)."""
    settings = settings or Settings()
    processes = start_all(settings.models_dir, settings.onnx_threads, settings.workers)
    store = TakeStore(settings.home)
    failed = store.recover()
    if failed:
        log.warning("%d take(s) were being made when the server last stopped; marked failed", failed)
    pool = TakePool(store, processes, settings.queue_size, settings.max_seconds)
    # The live process (server/live_process.py) uses both cores' worth of threads: it orders its own work.
    live = LiveHost(settings.models_dir, min(2, os.cpu_count() or 1), settings.live_config(), settings.live_sessions) \
        if settings.live_sessions > 0 else None

    app = FastAPI(title="Gesticulate", version=__version__, description="Speech in, 3D gestures out.",
                  lifespan=CountedLifespan(pool, store, live, settings.live_preload))
    # What the routes' dependencies (server.deps) read.
    app.state.settings = settings
    app.state.store = store
    app.state.pool = pool
    app.state.live = live
    app.state.limiter = RateLimiter(settings.rate_limit, settings.rate_window_s)
    app.state.samples = {t.id: t for t in find_takes(settings.data_root)}
    app.state.motion_cache = MotionCache(settings.motion_cache_size)
    app.state.library = load_library(settings.library_dir) if (settings.library_dir / "manifest.json").is_file() else None
    idle_file = settings.models_dir / "idle" / "idle.npz"
    app.state.idle = motion_to_json(load_idle(idle_file)) if idle_file.is_file() else None

    app.add_middleware(NoSniff)
    if settings.cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=list(settings.cors_origins), allow_methods=["GET", "POST", "DELETE"],
                           allow_headers=["*"], expose_headers=["Retry-After"])
    app.add_exception_handler(RequestValidationError, invalid_request)  # type: ignore[arg-type]
    app.add_exception_handler(Exception, internal_error)
    for router in (*ROUTERS, live_route.router):
        app.include_router(router)
    _mount_frontend(app, settings.frontend_dist)
    return app


async def invalid_request(_: Request, err: RequestValidationError) -> JSONResponse:
    """FastAPI's own checks (e.g. a missing upload field) answer like ours: `detail` is one readable string."""
    parts = [f"{'.'.join(str(p) for p in e.get('loc', ())[1:]) or 'request'}: {e.get('msg', 'invalid')}"
             for e in err.errors()]
    return JSONResponse({"detail": "; ".join(parts) or "invalid request"}, status_code=422)


async def internal_error(_: Request, err: Exception) -> JSONResponse:
    log.error("unhandled error", exc_info=err)
    return JSONResponse({"detail": "internal server error (see the server log)"}, status_code=500)


def _mount_frontend(app: FastAPI, dist: Path) -> None:
    if (dist / "index.html").is_file():
        app.mount("/", StaticFiles(directory=dist, html=True), name="frontend")
        return

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    def no_frontend() -> str:
        return "<p>The frontend is not built: run <code>make run</code> (it builds it).</p>"
