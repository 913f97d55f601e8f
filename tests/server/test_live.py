"""``/api/live`` end to end on the real models: a session becomes a take, and every bad input or fault is refused
with its message and close code (docs/LIVE.md, docs/RELIABILITY.md)."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import struct
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from gesticulate.constants import FPS
from gesticulate.pipeline.synthesize import frames_for
from gesticulate.server.live_process import CRASHED, FRAMES, FRAMES_HEAD, Slot
from gesticulate.server.routes.live import _in_time
from tests.server.helpers import SENTENCE, espeak, resample_linear, wav_samples

RATE = 16000
LIMIT_S = 4.0  # this app's GESTICULATE_LIVE_MAX_SECONDS
# This app's delay: long enough that no frame misses its deadline on a machine busy with other tests (the default
# delay is measured by benchmarks/bench_live.py; dropping late frames is tested on its own below).
DELAY_S = 3.0


@pytest.fixture(scope="module")
def client(app_client: Any) -> TestClient:
    c: TestClient = app_client(live_sessions=2, live_max_seconds=LIMIT_S, live_delay_s=DELAY_S)
    return c


@pytest.fixture(scope="module")
def voice() -> np.ndarray:
    """espeak-ng saying SENTENCE (~2.8 s) at 16 kHz."""
    x, rate = wav_samples(espeak(SENTENCE))
    return resample_linear(x, rate, RATE)


def start(**changes: Any) -> str:
    return json.dumps({"type": "start", "sampleRate": RATE, "format": "s16le", "style": "calm", "seed": 0, "save": True,
                       **changes})


def pcm(x: np.ndarray) -> bytes:
    return (np.clip(x, -1, 1) * 32767).round().astype("<i2").tobytes()


def stream(ws: Any, x: np.ndarray, pace: float = 1.3, chunk_s: float = 0.1) -> None:
    """Send the samples as a microphone would (``pace`` times real time)."""
    step = int(chunk_s * RATE)
    t0 = time.monotonic()
    for i in range(0, len(x), step):
        time.sleep(max(0.0, t0 + i / RATE / pace - time.monotonic()))
        ws.send_bytes(pcm(x[i : i + step]))


def until_closed(ws: Any) -> tuple[list[dict[str, Any]], int]:
    messages = []
    while True:
        m = ws.receive()
        if m["type"] == "websocket.close":
            return messages, int(m["code"])
        messages.append(json.loads(m["text"]))


def ready(ws: Any, **changes: Any) -> dict[str, Any]:
    ws.send_text(start(**changes))
    msg = json.loads(ws.receive_text())
    assert msg["type"] == "ready", msg
    return dict(msg)


def live_threads(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("Threads:"):
            return int(line.split()[1])
    raise AssertionError("no thread count")


def wait_idle(client: TestClient, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while client.app.state.live.count:  # type: ignore[attr-defined]
        assert time.monotonic() < deadline, "the live session was not freed"
        time.sleep(0.1)


@pytest.fixture
def session(client: TestClient) -> Iterator[Any]:
    with client.websocket_connect("/api/live") as ws:
        yield ws
    wait_idle(client)


def test_a_session_becomes_a_take(client: TestClient, voice: np.ndarray) -> None:
    with client.websocket_connect("/api/live") as ws:
        hello = ready(ws, style="excited")
        assert hello["fps"] == FPS and hello["maxSeconds"] == LIMIT_S and hello["delaySeconds"] == DELAY_S
        assert "Hips" in hello["joints"]
        stream(ws, np.concatenate([voice, np.zeros(RATE // 2, np.float32)]))
        ws.send_text(json.dumps({"type": "stop"}))
        messages, code = until_closed(ws)
    assert code == 1000
    frames = [m for m in messages if m["type"] == "frames"]
    n = frames_for(len(voice) + RATE // 2, RATE)
    assert [m["start"] for m in frames] == list(np.cumsum([0] + [len(m["frames"]) for m in frames[:-1]]))
    assert sum(len(m["frames"]) for m in frames) == n
    assert len(frames[0]["frames"][0]["q"]) == len(hello["joints"]) and len(frames[0]["frames"][0]["root"]) == 3
    heard = [w["word"] for m in messages if m["type"] == "words" for w in m["words"]]
    # The rolling window's passes fall where the timing puts them, so the words at the very end may be cut
    # differently run to run (a CI run heard "... happy to" without "see"); one from the middle must be there.
    assert "happy" in heard, heard
    take_id = messages[-1]["id"]
    assert messages[-1]["type"] == "take"
    take = client.get(f"/api/takes/{take_id}").json()
    assert take["status"] == "done" and take["filename"] == "live" and take["frames"] == n
    assert abs(take["duration"] - (len(voice) + RATE // 2) / RATE) < 0.01 and take["words"] == len(heard)
    motion = client.get(f"/api/takes/{take_id}/motion").json()
    assert len(motion["frames"]) == n and [w["word"] for w in motion["words"]] == heard
    assert motion["meta"]["live"] is True
    # The take's motion is the frames that were sent (kept on disk as float32 meanwhile).
    sent = [f for m in frames for f in m["frames"]]
    assert np.allclose([f["q"] for f in motion["frames"]], [f["q"] for f in sent], atol=1e-4)
    assert np.allclose([f["root"] for f in motion["frames"]], [f["root"] for f in sent], atol=1e-2)
    assert client.get(f"/api/takes/{take_id}/bvh").text.startswith("HIERARCHY")
    audio, rate = wav_samples(client.get(f"/api/takes/{take_id}/audio").content)
    assert rate == RATE and len(audio) == len(voice) + RATE // 2


def test_another_origin_is_closed_before_anything_is_sent(client: TestClient) -> None:
    with client.websocket_connect("/api/live", headers={"origin": "http://elsewhere.example"}) as ws:
        assert ws.receive() == {"type": "websocket.close", "code": 1008, "reason": "origin not allowed"}
    with client.websocket_connect("/api/live", headers={"origin": "http://testserver"}) as ws:
        ready(ws, save=False)  # the page's own origin
        ws.send_text(json.dumps({"type": "stop"}))
        assert until_closed(ws)[1] == 1000


@pytest.mark.parametrize(("first", "code", "says"), [
    (start(sampleRate=44100), 1003, "16000 Hz"),
    (start(format="f32le"), 1003, "s16le"),
    (b"\x00\x01" * 100, 1003, "before the start"),
    ("hello", 4400, "JSON start"),
    (json.dumps({"type": "begin"}), 4400, "start"),
    (start(seed=-1), 4400, "seed"),
])
def test_a_bad_start_is_refused(client: TestClient, first: str | bytes, code: int, says: str) -> None:
    with client.websocket_connect("/api/live") as ws:
        if isinstance(first, bytes):
            ws.send_bytes(first)
        else:
            ws.send_text(first)
        messages, closed = until_closed(ws)
    assert closed == code and messages[-1]["type"] == "error" and says in messages[-1]["message"]


def test_an_oversized_message_is_refused(client: TestClient, session: Any) -> None:
    ready(session, save=False)
    session.send_bytes(b"\x00" * (2 * RATE + 2))
    messages, code = until_closed(session)
    assert code == 1009 and "at most 1 s" in messages[-1]["message"]


def test_a_malformed_message_after_the_start_is_refused(client: TestClient, session: Any) -> None:
    ready(session, save=False)
    session.send_text(json.dumps({"type": "pause"}))
    messages, code = until_closed(session)
    assert code == 4400 and messages[-1]["type"] == "error"


def test_audio_faster_than_real_time_is_refused(client: TestClient, session: Any, voice: np.ndarray) -> None:
    ready(session, save=False)
    for i in range(0, len(voice), RATE // 10):  # all at once
        session.send_bytes(pcm(voice[i : i + RATE // 10]))
    messages, code = until_closed(session)
    assert code == 1008 and "faster than real time" in messages[-1]["message"]


def test_silence_makes_a_still_take_without_words(client: TestClient) -> None:
    with client.websocket_connect("/api/live") as ws:
        ready(ws)
        stream(ws, np.zeros(2 * RATE, np.float32), pace=1.4, chunk_s=0.25)
        ws.send_text(json.dumps({"type": "stop"}))
        messages, code = until_closed(ws)
    assert code == 1000 and not [m for m in messages if m["type"] == "words"]
    assert sum(len(m["frames"]) for m in messages if m["type"] == "frames") == 2 * int(FPS)
    take = client.get(f"/api/takes/{messages[-1]['id']}").json()
    assert take["status"] == "done" and take["words"] == 0


def test_a_session_over_the_time_limit_is_saved_then_closed(client: TestClient, voice: np.ndarray) -> None:
    with client.websocket_connect("/api/live") as ws:
        ready(ws)
        long = np.concatenate([voice, voice])[: int((LIMIT_S + 1) * RATE)]
        with contextlib.suppress(Exception):  # the server may close while the last chunks are sent
            stream(ws, long, pace=1.4)
        messages, code = until_closed(ws)
    assert code == 4408
    assert [m["type"] for m in messages[-2:]] == ["take", "error"] and "at most 4 s" in messages[-1]["message"]
    take = client.get(f"/api/takes/{messages[-2]['id']}").json()
    assert take["status"] == "done" and abs(take["duration"] - LIMIT_S) < 0.01
    assert take["frames"] == frames_for(int(LIMIT_S * RATE), RATE)


def test_more_sessions_than_allowed_are_told_when_to_retry(client: TestClient) -> None:
    with client.websocket_connect("/api/live") as a, client.websocket_connect("/api/live") as b:
        ready(a, save=False)
        ready(b, save=False)
        with client.websocket_connect("/api/live") as c:
            c.send_text(start())
            messages, code = until_closed(c)
        assert code == 1013 and messages[-1]["retryAfter"] >= 1 and "too many live sessions" in messages[-1]["message"]
        for ws in (a, b):
            ws.send_text(json.dumps({"type": "stop"}))
            assert until_closed(ws)[1] == 1000
    wait_idle(client)
    assert not client.get("/api/takes").json()["takes"] or all(
        t["status"] in ("done", "failed") for t in client.get("/api/takes").json()["takes"])


def test_a_dropped_connection_frees_the_session_and_keeps_the_take(client: TestClient, voice: np.ndarray) -> None:
    live = client.app.state.live  # type: ignore[attr-defined]
    wait_idle(client)
    before_ids = {t["id"] for t in client.get("/api/takes").json()["takes"]}
    threads_here = threading.active_count()
    with client.websocket_connect("/api/live") as ws:
        ready(ws)
        pid = live.pid
        threads_there = live_threads(pid)
        stream(ws, voice[: int(1.5 * RATE)])  # mid-sentence
    wait_idle(client)
    assert live.pid == pid and live_threads(pid) == threads_there  # the same process, no thread left behind
    assert threading.active_count() <= threads_here
    new = [t for t in client.get("/api/takes").json()["takes"] if t["id"] not in before_ids]
    assert len(new) == 1 and new[0]["status"] == "done" and abs(new[0]["duration"] - 1.5) < 0.01
    assert new[0]["frames"] == frames_for(int(1.5 * RATE), RATE)
    # Another session works as before.
    with client.websocket_connect("/api/live") as ws:
        ready(ws, save=False)
        ws.send_text(json.dumps({"type": "stop"}))
        assert until_closed(ws)[1] == 1000


def test_a_crashed_live_process_fails_the_take_and_is_replaced(client: TestClient, voice: np.ndarray) -> None:
    live = client.app.state.live  # type: ignore[attr-defined]
    wait_idle(client)
    with client.websocket_connect("/api/live") as ws:
        ready(ws)
        pid = live.pid
        stream(ws, voice[:RATE])
        os.kill(pid, signal.SIGKILL)
        messages, code = until_closed(ws)
    assert code == 1011 and messages[-1] == {"type": "error", "message": CRASHED}
    wait_idle(client)
    newest = client.get("/api/takes").json()["takes"][0]
    assert newest["filename"] == "live" and newest["status"] == "failed" and newest["error"] == CRASHED
    with client.websocket_connect("/api/live") as ws:  # a new process
        ready(ws, save=False)
        assert live.pid not in (None, pid)
        ws.send_text(json.dumps({"type": "stop"}))
        assert until_closed(ws)[1] == 1000


def test_frames_past_their_deadline_are_dropped_not_queued() -> None:
    """A slow or paused page: what can no longer be shown in time leaves the queue and is not sent."""
    import asyncio

    loop = asyncio.new_event_loop()
    try:
        slot = Slot(1, loop, delay_s=1.0, audio_t0=time.monotonic() - 10.0)  # frame k is due at now - 9 s + k / 30

        def record(first: int, count: int) -> bytes:
            body = {"type": "frames", "start": first, "frames": [{"root": [0, 0, k], "q": []} for k in range(count)]}
            return FRAMES_HEAD.pack(first, count) + json.dumps(body).encode()

        for first in range(0, 300, 15):  # frames 0..299: the ones before 270 are past their deadline
            slot.push(FRAMES, record(first, 15))
        slot.push(FRAMES, record(600, 15))  # due in 11 s
        assert [struct.unpack_from("<I", p)[0] for _, p in slot.inbox] == [270, 285, 600]
        assert slot.dropped_frames == 270
        partly = _in_time(slot, record(266, 30))  # frames 266..295: the first ones are late, the page skips them
        assert partly is not None and json.loads(partly)["start"] == 266
        assert _in_time(slot, record(0, 30)) is None
        assert slot.dropped_frames == 300
    finally:
        loop.close()
