"""``/api/live``: a WebSocket per live session (the protocol is docs/LIVE.md).

The connection's coroutine only checks and passes records on: the audio to the live process
(server/live_process.py), its messages back. Every refusal is a message the page can show and a
close code (origin 1008 before anything is sent; format 1003; size 1009; pace 1008; too many
sessions 1013 with ``retryAfter``; malformed 4400; over the time limit 4408, after the take).
A frames message that can no longer reach the page before its last frame's deadline is dropped
here, never queued.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import json
import logging
import time
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit

from fastapi import APIRouter, WebSocket, WebSocketDisconnect
from starlette.concurrency import run_in_threadpool

from gesticulate.constants import FPS
from gesticulate.pipeline.live import RATE, LiveRequest
from gesticulate.server.deps import LiveDep, LiveSettingsDep, LiveStoreDep
from gesticulate.server.live_process import AUDIO, CRASHED, DROP, END, FRAMES, FRAMES_HEAD, STOP, TEXT, LiveHost, Slot
from gesticulate.server.settings import Settings
from gesticulate.server.store import TakeStore, new_take_id, utc_now
from gesticulate.server.uploads import MAX_SEED

log = logging.getLogger("gesticulate.server")
router = APIRouter(tags=["live"])

MAX_CHUNK_BYTES = 2 * RATE  # one second of s16le mono
START_WAIT_S = 10.0  # the start message must come this soon after connecting
# Faster than real time: more audio than this many times the wall clock since the first sample, past a grace.
PACE_LIMIT = 1.5
PACE_GRACE_S = 2.0
LIVE_FILENAME = "live"

CLOSE_DONE, CLOSE_FORMAT, CLOSE_POLICY, CLOSE_TOO_BIG, CLOSE_ERROR, CLOSE_BUSY = 1000, 1003, 1008, 1009, 1011, 1013
CLOSE_MALFORMED, CLOSE_TIME_LIMIT = 4400, 4408


class Refusal(Exception):
    """End the session: tell the page ``message`` (unless ``silent``), then close with ``code``."""

    def __init__(self, code: int, message: str, retry_after: int | None = None, silent: bool = False) -> None:
        super().__init__(message)
        self.code, self.message, self.retry_after, self.silent = code, message, retry_after, silent


@dataclass
class Start:
    request: LiveRequest


def origin_allowed(websocket: WebSocket, settings: Settings) -> bool:
    """As CORS is today: the page's own origin, or one of ``cors_origins``; a client that sends none (no browser) too."""
    origin = websocket.headers.get("origin")
    if origin is None:
        return True
    if origin in settings.cors_origins:
        return True
    host = websocket.headers.get("host", "")
    return urlsplit(origin).netloc.lower() == host.lower() and host != ""


def parse_start(text: str) -> Start:
    try:
        msg = json.loads(text)
    except ValueError:
        raise Refusal(CLOSE_MALFORMED, "the first message must be the JSON start message") from None
    if not isinstance(msg, dict) or msg.get("type") != "start":
        raise Refusal(CLOSE_MALFORMED, 'the first message must be {"type": "start", ...}')
    if msg.get("sampleRate") != RATE or msg.get("format") != "s16le":
        raise Refusal(CLOSE_FORMAT, f"live audio must be {RATE} Hz mono 16-bit little-endian PCM "
                                    f'("sampleRate": {RATE}, "format": "s16le"), got {msg.get("sampleRate")!r} '
                                    f'{msg.get("format")!r}')
    style, seed, save = msg.get("style", ""), msg.get("seed", 0), msg.get("save", True)
    if not isinstance(style, str) or not isinstance(save, bool) or isinstance(seed, bool) or not isinstance(seed, int) \
            or not 0 <= seed <= MAX_SEED:
        raise Refusal(CLOSE_MALFORMED, f'"style" must be text, "seed" an integer in 0..{MAX_SEED}, "save" true or false')
    return Start(LiveRequest(style, seed, save).checked())


@router.websocket("/api/live")
async def live(websocket: WebSocket, host: LiveDep, settings: LiveSettingsDep, store: LiveStoreDep) -> None:
    if not origin_allowed(websocket, settings):
        await websocket.accept()
        await websocket.close(CLOSE_POLICY, "origin not allowed")
        return
    await websocket.accept()
    slot: Slot | None = None
    take_id: str | None = None
    opened = False  # once the process has the session, its END frees the place and finishes the record
    ended = False
    try:
        start = await _first_message(websocket)
        if host is None:
            raise Refusal(CLOSE_BUSY, "live mode is off on this server")
        slot = host.admit()
        if slot is None:
            wait = host.retry_after()
            raise Refusal(CLOSE_BUSY, f"too many live sessions at once: try again in {wait} s", retry_after=wait)
        if start.request.save:
            take_id = new_take_id()
            await run_in_threadpool(_create_record, store, take_id, start.request)
        slot.finish = functools.partial(_finish_record, store, take_id)
        spec = {"style": start.request.style, "seed": start.request.seed,
                "folder": str(store.folder(take_id)) if take_id else None}
        error = await host.open(slot, spec)
        if error is not None:
            raise Refusal(CLOSE_ERROR, error)
        opened = True
        await websocket.send_text(json.dumps({
            "type": "ready", "session": f"l_{slot.number}", "fps": FPS, "joints": host.joints,
            "delaySeconds": host.config.delay_s, "maxSeconds": host.config.max_seconds}))
        await _run(websocket, host, slot, take_id)
        ended = True
    except Refusal as refusal:
        await _refuse(websocket, refusal)
    except WebSocketDisconnect:
        pass
    finally:
        if slot is not None and host is not None:
            if not opened:
                host.release(slot)
                if take_id is not None:
                    await run_in_threadpool(store.delete, take_id)
            elif not ended:  # this coroutine was cancelled (the server stops, or the client went): finish without it
                host.send(slot, DROP)


async def _first_message(websocket: WebSocket) -> Start:
    try:
        message = await asyncio.wait_for(websocket.receive(), START_WAIT_S)
    except TimeoutError:
        raise Refusal(CLOSE_MALFORMED, f"no start message within {START_WAIT_S:g} s") from None
    if message["type"] == "websocket.disconnect":
        raise WebSocketDisconnect(message.get("code", 1000))
    if message.get("bytes") is not None:
        raise Refusal(CLOSE_FORMAT, "audio came before the start message")
    return parse_start(message.get("text") or "")


def _create_record(store: TakeStore, take_id: str, request: LiveRequest) -> None:
    """The take's record, ``running`` while the session lasts (a restart then marks it failed, as any take)."""
    import numpy as np

    doc = {"id": take_id, "status": "running", "stage": "live", "progress": 0.0, "error": None, "created": utc_now(),
           "finished": None, "filename": LIVE_FILENAME, "duration": 0.0, "style": request.style, "transcript": None,
           "gamma_requested": None, "seed": request.seed, "timings": {}}
    store.create(doc, np.zeros(0, np.float32), RATE)


async def _run(websocket: WebSocket, host: LiveHost, slot: Slot, take_id: str | None) -> None:
    """Audio in, messages out, until the process ends the session; then the take and the close."""
    state: dict[str, Refusal | None] = {"closing": None}  # the refusal that ends the session once its take is made
    sender = asyncio.create_task(_send_loop(websocket, slot))
    receiver = asyncio.create_task(_receive_loop(websocket, host, slot, state))
    try:
        end = await sender
    finally:
        receiver.cancel()
        with contextlib.suppress(asyncio.CancelledError, WebSocketDisconnect, Exception):
            await receiver
    closing = state["closing"]
    if closing is not None and closing.silent:
        return  # nobody is listening
    with contextlib.suppress(Exception):
        if end.get("taken"):
            await websocket.send_text(json.dumps({"type": "take", "id": take_id}))
        if closing is not None:
            await _refuse(websocket, closing)
        elif end.get("error"):
            await _refuse(websocket, Refusal(CLOSE_ERROR, str(end["error"])))
        else:
            await websocket.close(CLOSE_DONE)


def _finish_record(store: TakeStore, take_id: str | None, end: dict[str, Any]) -> bool:
    """The take's record done, failed (the process stopped), or gone (nothing saved); whether there is a take."""
    if take_id is None:
        return False
    if not end.get("saved"):
        if end.get("error") == CRASHED:
            store.update(take_id, status="failed", error=CRASHED, finished=utc_now())
        else:
            store.delete(take_id)
        return False
    fields = {k: end[k] for k in ("frames", "fps", "gamma", "inverted_prompt", "style", "words", "segments", "timings",
                                  "duration") if k in end}
    return store.update(take_id, status="done", stage="save", progress=1.0, finished=utc_now(), error=None,
                        **fields) is not None


async def _receive_loop(websocket: WebSocket, host: LiveHost, slot: Slot, state: dict[str, Refusal | None]) -> None:
    """The page's audio to the process, checked; any refusal stops the session (its take is still made)."""
    received = 0  # samples
    limit = int(host.config.max_seconds * RATE)
    try:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                raise WebSocketDisconnect(message.get("code", 1000))
            data = message.get("bytes")
            if data is not None:
                if len(data) > MAX_CHUNK_BYTES:
                    raise Refusal(CLOSE_TOO_BIG, f"an audio message may hold at most 1 s ({MAX_CHUNK_BYTES} bytes), "
                                                 f"got {len(data)} bytes")
                now = time.monotonic()
                if slot.audio_t0 is None:
                    slot.audio_t0 = now
                received += len(data) // 2
                if received / RATE > PACE_LIMIT * (now - slot.audio_t0) + PACE_GRACE_S:
                    raise Refusal(CLOSE_POLICY, "audio arrives faster than real time: send it as it is captured")
                over = received > limit
                keep = data[: max(0, len(data) - 2 * (received - limit))] if over else data
                if keep and not host.send(slot, AUDIO, keep):
                    raise Refusal(CLOSE_ERROR, "the server cannot take more live audio now: try again in a moment")
                if over:
                    raise Refusal(CLOSE_TIME_LIMIT, f"a live session lasts at most {host.config.max_seconds:g} s: "
                                                    "it was stopped and saved (if saving was on)")
                continue
            try:
                msg = json.loads(message.get("text") or "")
            except ValueError:
                msg = None
            if isinstance(msg, dict) and msg.get("type") == "stop":
                host.send(slot, STOP)
                return
            raise Refusal(CLOSE_MALFORMED, 'a text message after the start must be {"type": "stop"}')
    except Refusal as refusal:
        state["closing"] = refusal
        host.send(slot, STOP)
    except WebSocketDisconnect:
        state["closing"] = Refusal(CLOSE_DONE, "", silent=True)
        host.send(slot, DROP)


async def _send_loop(websocket: WebSocket, slot: Slot) -> dict[str, Any]:
    """The process's messages to the page until the session's END (returned, with ``taken``: whether it is a take)."""
    connected = True
    while True:
        await slot.wake.wait()
        slot.wake.clear()
        while slot.inbox:
            kind, payload = slot.inbox.popleft()
            if kind == END:
                return dict(json.loads(payload))
            if not connected:
                continue
            text = _in_time(slot, payload) if kind == FRAMES else payload.decode() if kind == TEXT else None
            if text is None:
                continue
            try:
                await websocket.send_text(text)
            except (WebSocketDisconnect, RuntimeError, OSError):
                connected = False  # the receiver sees the disconnect and drops the session


def _in_time(slot: Slot, payload: bytes) -> str | None:
    """A frames message's text, or None when even its last frame is past its deadline (dropped).

    A message partly late goes out whole: the page skips the frames it is too late for, and the event loop
    never parses the frames (a message is up to 110 frames of JSON).
    """
    start, count = FRAMES_HEAD.unpack_from(payload)
    if slot.deadline(start + count - 1) < time.monotonic():
        slot.dropped_frames += count
        return None
    return payload[FRAMES_HEAD.size :].decode()


async def _refuse(websocket: WebSocket, refusal: Refusal) -> None:
    body: dict[str, Any] = {"type": "error", "message": refusal.message}
    if refusal.retry_after is not None:
        body["retryAfter"] = refusal.retry_after
    with contextlib.suppress(Exception):
        await websocket.send_text(json.dumps(body))
        await websocket.close(refusal.code, refusal.message[:120])
