"""FastAPI application: the motion viewer's API, the takes API and the built frontend."""

from __future__ import annotations

import logging
from collections import OrderedDict
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import FastAPI, HTTPException, Request, UploadFile
from fastapi.exceptions import RequestValidationError
from fastapi.middleware.cors import CORSMiddleware
from fastapi.responses import HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.datastructures import MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from gesticulate import __version__
from gesticulate.formats.bvh import BvhError
from gesticulate.formats.motion_json import motion_to_json
from gesticulate.importers.catalog import Take, find_takes
from gesticulate.importers.detect import import_bvh_text
from gesticulate.library.store import GestureLibrary, load_library
from gesticulate.server.limits import RateLimiter
from gesticulate.server.models import ModelLoadError
from gesticulate.server.schemas import Health, errors
from gesticulate.server.settings import Settings
from gesticulate.server.store import TakeStore
from gesticulate.server.synth_process import start_all
from gesticulate.server.takes_routes import takes_router
from gesticulate.server.worker import TakePool

__all__ = ["ModelLoadError", "Settings", "create_app"]

MAX_BVH_BYTES = 32 * 1024 * 1024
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


class MotionCache:
    """The last few sample motions as JSON documents (retargeting takes ~0.1 s each)."""

    def __init__(self, size: int) -> None:
        self._size = size
        self._items: OrderedDict[str, dict[str, Any]] = OrderedDict()

    def get(self, take: Take) -> dict[str, Any]:
        if take.id in self._items:
            self._items.move_to_end(take.id)
            return self._items[take.id]
        doc = motion_to_json(take.load())
        doc["meta"].update({"id": take.id, "source": take.source, "style": take.style})
        self._items[take.id] = doc
        if len(self._items) > self._size:
            self._items.popitem(last=False)
        return doc


def create_app(settings: Settings | None = None) -> FastAPI:
    """The app; starts the worker processes first and waits for their models (`ModelLoadError` names a bad file)."""
    settings = settings or Settings()
    processes = start_all(settings.models_dir, settings.onnx_threads, settings.workers)
    store = TakeStore(settings.home)
    failed = store.recover()
    if failed:
        log.warning("%d take(s) were being made when the server last stopped; marked failed", failed)
    pool = TakePool(store, processes, settings.queue_size, settings.max_seconds)

    entered = 0

    @asynccontextmanager
    async def lifespan(_: FastAPI) -> AsyncIterator[None]:
        # Counted: a test client may run the lifespan of an app already running; only the last exit stops it.
        nonlocal entered
        entered += 1
        if entered == 1:
            pool.start()
        try:
            yield
        finally:
            entered -= 1
            if entered == 0:
                pool.stop()
                store.close()

    app = FastAPI(title="Gesticulate", version=__version__, description="Speech in, 3D gestures out.", lifespan=lifespan)
    app.state.settings = settings
    app.state.pool = pool
    app.add_middleware(NoSniff)
    if settings.cors_origins:
        app.add_middleware(CORSMiddleware, allow_origins=list(settings.cors_origins), allow_methods=["GET", "POST", "DELETE"],
                           allow_headers=["*"], expose_headers=["Retry-After"])

    @app.exception_handler(RequestValidationError)
    async def invalid_request(_: Request, err: RequestValidationError) -> JSONResponse:
        """FastAPI's own checks (e.g. a missing upload field) answer like ours: `detail` is one readable string."""
        parts = [f"{'.'.join(str(p) for p in e.get('loc', ())[1:]) or 'request'}: {e.get('msg', 'invalid')}"
                 for e in err.errors()]
        return JSONResponse({"detail": "; ".join(parts) or "invalid request"}, status_code=422)

    @app.exception_handler(Exception)
    async def internal_error(_: Request, err: Exception) -> JSONResponse:
        log.error("unhandled error", exc_info=err)
        return JSONResponse({"detail": "internal server error (see the server log)"}, status_code=500)

    app.include_router(takes_router(settings, store, pool, RateLimiter(settings.rate_limit, settings.rate_window_s)))
    takes = {t.id: t for t in find_takes(settings.data_root)}
    cache = MotionCache(settings.motion_cache_size)
    library: GestureLibrary | None = (
        load_library(settings.library_dir) if (settings.library_dir / "manifest.json").is_file() else None
    )

    @app.get("/api/health", response_model=Health)
    async def health() -> dict[str, Any]:
        """Answers at once, also while every worker is busy (it runs on the event loop and only reads counters)."""
        return {"status": "ok", "version": __version__, "queue": pool.state()}

    @app.get("/api/samples")
    def samples() -> list[dict[str, Any]]:
        """Real takes of the data folder that the viewer can play."""
        return [
            {"id": t.id, "source": t.source, "name": t.name, "style": t.style, "frames": t.frames, "fps": t.fps,
             "duration": round(t.duration, 3)}
            for t in takes.values()
        ]

    @app.get("/api/samples/{sample_id}/motion", responses=errors(404))
    def sample_motion(sample_id: str) -> dict[str, Any]:
        take = takes.get(sample_id)
        if take is None:
            raise HTTPException(404, f"no sample {sample_id!r}")
        return cache.get(take)

    @app.get("/api/library")
    def library_units() -> list[dict[str, Any]]:
        """Every semantic gesture unit: id, type, description, sentences, keywords, source."""
        if library is None:
            return []
        return [
            {"id": u.id, "type": u.type, "description": u.description, "sentences": list(u.sentences),
             "keywords": list(u.keywords), "source": u.source, "licence": u.licence,
             "duration": round(u.duration, 3), "frames": u.frames, "mirrored": u.mirrored}
            for u in library.units
        ]

    @app.get("/api/library/{unit_id}", responses=errors(404))
    def library_unit_motion(unit_id: str) -> dict[str, Any]:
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

    @app.post("/api/import/bvh", responses=errors(400, 413, 422))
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

    if (settings.frontend_dist / "index.html").is_file():
        app.mount("/", StaticFiles(directory=settings.frontend_dist, html=True), name="frontend")
    else:
        @app.get("/", response_class=HTMLResponse)
        def no_frontend() -> str:
            return "<p>The frontend is not built: run <code>make run</code> (it builds it).</p>"

    return app
