"""``/api/takes``: make a take from uploaded speech, follow it, fetch its motion, BVH, GLB and audio, delete it."""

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
from gesticulate.formats.gltf import CANONICAL, GltfError, take_glb
from gesticulate.formats.motion_json import motion_from_json
from gesticulate.pipeline import SynthesisError, SynthesisRequest
from gesticulate.server.deps import LimiterDep, PoolDep, SettingsDep, StoreDep
from gesticulate.server.schemas import TAKE_FORM, Take, TakeList, errors
from gesticulate.server.store import AUDIO_FILE, BVH_FILE, MOTION_FILE, TakeStore, new_take_id, utc_now, valid_take_id
from gesticulate.server.uploads import FormError, check_request_head, read_take_form
from gesticulate.server.worker import TakePool
from gesticulate.skeleton import canonical_skeleton

FINAL = ("done", "failed")
_POLL_S = 0.1
_KEEPALIVE_S = 15.0
router = APIRouter(prefix="/api/takes", tags=["takes"])


def public(doc: dict[str, Any], pool: TakePool) -> dict[str, Any]:
    """The record with the live progress of a take still in the pool."""
    live = pool.progress(doc["id"])
    if live is not None and doc["status"] not in FINAL:
        return {**doc, "status": live.status, "stage": live.stage, "progress": round(live.fraction, 4)}
    return doc


def find(store: TakeStore, take_id: str) -> dict[str, Any]:
    doc = store.get(take_id) if valid_take_id(take_id) else None
    if doc is None:
        raise HTTPException(404, "no such take")
    return doc


def finished_file(store: TakeStore, take_id: str, name: str) -> Path:
    doc = find(store, take_id)
    if doc["status"] != "done":
        why = f": {doc['error']}" if doc["status"] == "failed" else ""
        raise HTTPException(409, f"the take is not finished (status {doc['status']}{why})")
    return store.file(take_id, name)


@router.post("", status_code=202, response_model=Take, openapi_extra=TAKE_FORM,
             responses=errors(400, 404, 413, 415, 422, 429, 503))
async def create_take(request: Request, settings: SettingsDep, store: StoreDep, pool: PoolDep,
                      limiter: LimiterDep) -> dict[str, Any]:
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
        # The one decode of the upload: the worker reads the 16 kHz WAV saved from it.
        audio = await run_in_threadpool(decode_audio, form.audio, max_seconds=settings.max_seconds)
    except AudioDecodeError as err:
        raise HTTPException(422, str(err)) from None
    timings = {"decode": round(time.perf_counter() - t0, 4)}
    take_id = new_take_id()
    if not pool.reserve(take_id):
        raise _busy(pool)
    take = Take(
        id=take_id, status="queued", stage="decode", created=utc_now(), filename=form.filename,
        duration=round(audio.duration, 3), style=synth_request.style, transcript=synth_request.transcript,
        gamma_requested=synth_request.gamma, seed=synth_request.seed, timings=timings,
    )
    doc = take.model_dump()
    try:
        await run_in_threadpool(store.create, doc, audio.samples, audio.sample_rate)
    except BaseException:
        pool.release(take_id)
        raise
    pool.submit(take_id, synth_request, timings)
    return public(doc, pool)


@router.get("", response_model=TakeList)
def list_takes(store: StoreDep, pool: PoolDep) -> dict[str, Any]:
    """Every take, newest first."""
    return {"takes": [public(d, pool) for d in store.all_takes()]}


@router.get("/{take_id}", response_model=Take, responses=errors(404))
def get_take(take_id: str, store: StoreDep, pool: PoolDep) -> dict[str, Any]:
    return public(find(store, take_id), pool)


@router.get("/{take_id}/events", response_class=StreamingResponse, responses={
    200: {"content": {"text/event-stream": {}}, "description": "progress events, then `done` or `failed`; with "
          "`pieces=true` also `piece` events: the motion's frames as they are made (pipeline/stream.py)"},
    **errors(404, 422)})
async def take_events(take_id: str, request: Request, store: StoreDep, pool: PoolDep,
                      pieces: bool = False) -> StreamingResponse:
    # Store reads off the event loop: the store's lock may wait on a worker's commit (an fsync).
    await run_in_threadpool(find, store, take_id)
    return StreamingResponse(_events(take_id, request, store, pool, pieces), media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})


async def _events(take_id: str, request: Request, store: TakeStore, pool: TakePool,
                  pieces: bool = False) -> AsyncIterator[str]:
    last: dict[str, Any] | None = None
    quiet_since = time.monotonic()
    sent = 0  # pieces sent; the ones a finished take no longer holds are in its motion JSON
    while True:
        if pieces:
            for text in pool.pieces(take_id, sent):
                sent += 1
                quiet_since = time.monotonic()
                yield f"event: piece\ndata: {text}\n\n"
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


@router.get("/{take_id}/motion", response_class=FileResponse, responses={
    200: {"content": {"application/json": {}}, "description": "motion JSON (shared/motion.schema.json)"},
    **errors(404, 409)})
def take_motion(take_id: str, store: StoreDep) -> FileResponse:
    return FileResponse(finished_file(store, take_id, MOTION_FILE), media_type="application/json")


@router.get("/{take_id}/bvh", response_class=FileResponse, responses={
    200: {"content": {"text/plain": {}}, "description": "the take as a BVH file (a download)"}, **errors(404, 409)})
def take_bvh(take_id: str, store: StoreDep) -> FileResponse:
    path = finished_file(store, take_id, BVH_FILE)
    return FileResponse(path, media_type="text/plain; charset=utf-8", filename=f"{take_id}.bvh")


@router.get("/{take_id}/glb", response_class=Response, responses={
    200: {"content": {"model/gltf-binary": {}}, "description": "the take as glTF 2.0 binary: 30 fps quaternion channels and "
          "the hips' translation, on the canonical skeleton (a skinned stick figure) or a bundled character"},
    **errors(404, 409, 422)})
def take_glb_file(take_id: str, store: StoreDep, avatar: str = CANONICAL) -> Response:
    """``avatar``: ``canonical``, or a bundled character's id (``mannequin-f``, ``woman-casual``, ...)."""
    motion = motion_from_json(json.loads(finished_file(store, take_id, MOTION_FILE).read_text()), canonical_skeleton())
    try:
        data = take_glb(motion, avatar)
    except GltfError as e:
        raise HTTPException(422, str(e)) from None
    name = f"{take_id}.glb" if avatar == CANONICAL else f"{take_id}-{avatar}.glb"
    return Response(data, media_type="model/gltf-binary", headers={"Content-Disposition": f'attachment; filename="{name}"'})


@router.get("/{take_id}/audio", response_class=FileResponse, responses={
    200: {"content": {"audio/wav": {}}, "description": "the decoded speech, 16 kHz mono 16-bit"}, **errors(404)})
def take_audio(take_id: str, store: StoreDep) -> FileResponse:
    find(store, take_id)
    return FileResponse(store.file(take_id, AUDIO_FILE), media_type="audio/wav")


@router.delete("/{take_id}", status_code=204, response_class=Response, responses=errors(404, 409))
def delete_take(take_id: str, store: StoreDep, pool: PoolDep) -> Response:
    find(store, take_id)
    live = pool.progress(take_id)
    if live is not None and not (live.status == "queued" and pool.cancel_queued(take_id)):
        raise HTTPException(409, "the take is being made: delete it when it is finished")
    store.delete(take_id)
    return Response(status_code=204)


def _busy(pool: TakePool) -> HTTPException:
    wait = pool.retry_after()
    return HTTPException(503, f"the server is busy making other takes: try again in {wait} s",
                         headers={"Retry-After": str(wait)})


def _sse(event: str, data: dict[str, Any]) -> str:
    return f"event: {event}\ndata: {json.dumps(data)}\n\n"
