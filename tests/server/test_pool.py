"""The bounded pool: queue full -> 503 with Retry-After; /api/health stays quick while every worker is busy."""

from __future__ import annotations

import os
import signal
import time

import pytest

from tests.server.helpers import espeak, post_take, wait_finished

LONG = ("The quick brown fox jumps over the lazy dog while the band plays on. "
        "I would like to tell you a story about a small town by the sea.")


@pytest.fixture(scope="module")
def client(app_client):
    return app_client(workers=1, queue_size=1)


def test_queue_full_is_503_with_retry_after_and_health_stays_quick(client, speech, record_response):
    first = post_take(client, espeak(LONG))  # about 9 s, recognised: the one worker is busy for seconds
    second = post_take(client, speech)
    third = post_take(client, speech)
    record_response("a take while the pool is full (1 worker, queue 1)", third)
    assert (first.status_code, second.status_code) == (202, 202)
    assert third.status_code == 503
    assert int(third.headers["retry-after"]) >= 1 and "busy" in third.json()["detail"]
    assert client.get("/api/health").json()["queue"] == {"running": 1, "queued": 1, "capacity": 2}

    # While the worker makes the long take: every health answer in under 100 ms.
    latencies = []
    while client.get(f"/api/takes/{first.json()['id']}").json()["status"] != "done" and len(latencies) < 400:
        t0 = time.perf_counter()
        r = client.get("/api/health")
        latencies.append(time.perf_counter() - t0)
        assert r.status_code == 200
        time.sleep(0.02)
    assert len(latencies) >= 10, "the long take finished too quickly to measure anything"
    # The bound is for the server; on a CPU shared with other jobs a rare answer can wait for the scheduler, so the
    # 95th percentile must meet it and none may come near what a blocked event loop would give (seconds).
    latencies.sort()
    p95 = latencies[int(0.95 * (len(latencies) - 1))]
    assert p95 < 0.1, f"95th percentile health answer {p95 * 1000:.0f} ms"
    assert latencies[-1] < 0.5, f"slowest health answer {latencies[-1] * 1000:.0f} ms"

    assert wait_finished(client, second.json()["id"])["status"] == "done"
    assert post_take(client, speech, transcript="hello").status_code == 202  # room again


def test_a_worker_process_that_dies_fails_its_take_and_is_replaced(client, speech):
    from gesticulate.server.synth_process import CRASHED

    pool = client.app.state.pool
    take = post_take(client, espeak(LONG)).json()
    deadline = time.monotonic() + 30
    while client.get(f"/api/takes/{take['id']}").json()["status"] != "running" and time.monotonic() < deadline:
        time.sleep(0.02)
    pid = pool.processes[0].pid
    os.kill(pid, signal.SIGKILL)  # as if the native code of a take crashed
    failed = wait_finished(client, take["id"])
    assert failed["status"] == "failed" and failed["error"] == CRASHED
    assert client.get("/api/health").json()["status"] == "ok"
    again = post_take(client, speech, transcript="hello there")
    assert again.status_code == 202
    assert wait_finished(client, again.json()["id"], timeout=120)["status"] == "done"
    assert pool.processes[0].pid != pid
