"""The takes API: make a take from uploaded speech, follow it, fetch its motion, BVH and audio, delete it."""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

from fastapi import APIRouter, HTTPException, Request, Response
from fastapi.responses import FileResponse, StreamingResponse
from starlette.concurrency import run_in_threadpool

from gesticulate.audio.decode import AudioDecodeError, decode_audio
from gesticulate.pipeline import SynthesisError, SynthesisRequest
from gesticulate.server.limits import RateLimiter
from gesticulate.server.schemas import TAKE_FORM, Take, TakeList, errors
from gesticulate.server.settings import Settings
from gesticulate.server.store import AUDIO_FILE, BVH_FILE, MOTION_FILE, TakeStore, new_take_id, utc_now, valid_take_id
from gesticulate.server.uploads import FormError, check_request_head, read_take_form
from gesticulate.server.worker import TakePool

FINAL = ("done", "failed")
_POLL_S = 0.1
_KEEPALIVE_S = 15.0


def takes_router(settings: Settings, store: TakeStore, pool: TakePool, limiter: RateLimiter) -> APIRouter:
    router = APIRouter(prefix="/api")

    def public(doc: dict[str, Any]) -> dict[str, Any]:
        """The record with the live progress of a take still in the pool."""
        live = pool.progress(doc["id"])
        if live is not None and doc["status"] not in FINAL:
            return {**doc, "status": live.status, "stage": live.stage, "progress": round(live.fraction, 4)}
        return doc

    def find(take_id: str) -> dict[str, Any]:
        doc = store.get(take_id) if valid_take_id(take_id) else None
        if doc is None:
            raise HTTPException(404, "no such take")
        return doc

    def finished_file(take_id: str, name: str) -> Path:
        doc = find(take_id)
        if doc["status"] != "done":
            why = f": {doc['error']}" if doc["status"] == "failed" else ""
            raise HTTPException(409, f"the take is not finished (status {doc['status']}{why})")
        return store.file(take_id, name)

    @router.post("/takes", status_code=202, response_model=Take, openapi_extra=TAKE_FORM,
                 responses=errors(400, 404, 413, 415, 422, 429, 503))
    async def create_take(request: Request) -> dict[str, Any]:
        """Upload speech to make a take; answers at once (202) and makes it in the background."""
        try:
            # Cheap refusals first, before any of the body is read.
            check_request_head(request, settings.max_upload_bytes)
            client = request.client.host if request.client else "unknown"
            wait = limiter.check(client)
            if wait is not None:
                raise HTTPException(429, f"too many takes from this address: try again in {wait} s",
                                    headers={"Retry-After": str(wait)})
            if pool.is_full():
                raise _busy(pool)
            form = await read_take_form(request, settings.max_upload_bytes)
        except FormError as err:
            raise HTTPException(err.status, err.detail) from None
        try:
            synth_request = SynthesisRequest(form.style, form.transcript, form.gamma, form.seed).checked()
        except SynthesisError as err:
            raise HTTPException(422, str(err)) from None
        t0 = time.perf_counter()
        try:
            audio = await run_in_threadpool(decode_audio, form.audio, max_seconds=settings.max_seconds)
        except AudioDecodeError as err:
            raise HTTPException(422, str(err)) from None
        timings = {"decode": round(time.perf_counter() - t0, 4)}
        take_id = new_take_id()
        if not pool.reserve(take_id):
            raise _busy(pool)
        doc = {
            "id": take_id, "status": "queued", "stage": "decode", "progress": 0.0, "error": None, "created": utc_now(),
            "finished": None, "filename": form.filename, "duration": round(audio.duration, 3), "frames": None, "fps": None,
            "style": synth_request.style, "transcript": synth_request.transcript, "gamma_requested": synth_request.gamma,
            "gamma": None, "inverted_prompt": None, "seed": synth_request.seed, "words": None, "segments": None,
            "timings": timings,
        }
        try:
            await run_in_threadpool(store.create, doc, audio.samples, audio.sample_rate)
        except BaseException:
            pool.release(take_id)
            raise
        pool.submit(take_id, synth_request, timings)
        return public(doc)

    @router.get("/takes", response_model=TakeList)
    def list_takes() -> dict[str, Any]:
        """Every take, newest first."""
        return {"takes": [public(d) for d in store.all_takes()]}

    @router.get("/takes/{take_id}", response_model=Take, responses=errors(404))
    def get_take(take_id: str) -> dict[str, Any]:
        return public(find(take_id))

    @router.get("/takes/{take_id}/events", response_class=StreamingResponse, responses={
        200: {"content": {"text/event-stream": {}}, "description": "progress events, then `done` or `failed`"},
        **errors(404)})
    async def take_events(take_id: str, request: Request) -> StreamingResponse:
        # Store reads off the event loop: the store's lock may wait on a worker's commit (an fsync).
        await run_in_threadpool(find, take_id)
        return StreamingResponse(_events(take_id, request), media_type="text/event-stream",
                                 headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})

    async def _events(take_id: str, request: Request) -> AsyncIterator[str]:
        last: dict[str, Any] | None = None
        quiet_since = time.monotonic()
        while True:
            live = pool.progress(take_id)
            if live is None:
                doc = await run_in_threadpool(store.get, take_id)
                if doc is None:
                    yield _sse("failed", {"id": take_id, "status": "failed", "error": "the take was deleted"})
                    return
                if doc["status"] in FINAL:
                    yield _sse(doc["status"], Take.model_validate(doc).model_dump())
                    return
            elif (event := live.event()) != last:
                last = event
                quiet_since = time.monotonic()
                yield _sse("progress", event)
            if time.monotonic() - quiet_since > _KEEPALIVE_S:
                quiet_since = time.monotonic()
                yield ": keep-alive\n\n"
            if await request.is_disconnected():
                return
            await asyncio.sleep(_POLL_S)

    @router.get("/takes/{take_id}/motion", response_class=FileResponse, responses={
        200: {"content": {"application/json": {}}, "description": "motion JSON (shared/motion.schema.json)"},
        **errors(404, 409)})
    def take_motion(take_id: str) -> FileResponse:
        return FileResponse(finished_file(take_id, MOTION_FILE), media_type="application/json")

    @router.get("/takes/{take_id}/bvh", response_class=FileResponse, responses={
        200: {"content": {"text/plain": {}}, "description": "the take as a BVH file (a download)"}, **errors(404, 409)})
    def take_bvh(take_id: str) -> FileResponse:
        path = finished_file(take_id, BVH_FILE)
        return FileResponse(path, media_type="text/plain; charset=utf-8", filename=f"{take_id}.bvh")

    @router.get("/takes/{take_id}/audio", response_class=FileResponse, responses={
        200: {"content": {"audio/wav": {}}, "description": "the decoded speech, 16 kHz mono 16-bit"}, **errors(404)})
    def take_audio(take_id: str) -> FileResponse:
        find(take_id)
        return FileResponse(store.file(take_id, AUDIO_FILE), media_type="audio/wav")

    @router.delete("/takes/{take_id}", status_code=204, response_class=Response, responses=errors(404, 409))
    def delete_take(take_id: str) -> Response:
        find(take_id)
        live = pool.progress(take_id)
        if live is not None and not (live.status == "queued" and pool.cancel_queued(take_id)):
            raise HTTPException(409, "the take is being made: delete it when it is finished")
        store.delete(take_id)
        return Response(status_code=204)

    return router


def _busy(pool: TakePool) -> HTTPException:
    wait = pool.retry_after()
    return HTTPException(503, f"the server is busy making other takes: try again in {wait} s",
                         headers={"Retry-After": str(wait)})


def _sse(event: str, data: dict[str, Any]) -> str:
    return f"event: {event}\ndata: {json.dumps(data)}\n\n"
