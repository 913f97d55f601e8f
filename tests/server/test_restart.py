"""Issue #8 faults: a real server killed with SIGKILL mid-take and started again on the same take folder.

The finished take must be there and intact, the interrupted one `failed` with a message, nothing
half-written; an upload cut off by the client must leave nothing behind.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from gesticulate.formats.bvh import parse_bvh
from gesticulate.server.store import INTERRUPTED
from tests.server.helpers import SENTENCE, espeak, wav_bytes, wav_samples

LONG_TEXT = " ".join([
    "Good morning everyone, and thank you for coming to the museum today.",
    "This hall shows how people have talked with their hands for thousands of years.",
    "When you speak, your arms and fingers tell a story of their own.",
    "Please try the kiosk in the corner and watch the figure move with your voice.",
    "We hope you enjoy the exhibition, and do come back soon.",
])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, home: Path, log: Path) -> None:
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        env = {**os.environ, "GESTICULATE_HOME": str(home), "GESTICULATE_WORKERS": "1",
               "GESTICULATE_DATA": str(home.parent / "no-data")}
        self.log = log.open("ab")
        self.proc = subprocess.Popen([sys.executable, "-m", "gesticulate", "serve", "--port", str(self.port)],
                                     env=env, stdout=self.log, stderr=subprocess.STDOUT)
        self.http = httpx.Client(base_url=self.url, timeout=30)
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            assert self.proc.poll() is None, log.read_text()
            try:
                if self.http.get("/api/health").status_code == 200:
                    return
            except httpx.TransportError:
                time.sleep(0.2)
        raise AssertionError(f"the server did not start: {log.read_text()}")

    def stop(self, kill: bool = False) -> None:
        self.http.close()
        if kill:
            self.proc.kill()  # SIGKILL: no shutdown code runs
        else:
            self.proc.terminate()
        self.proc.wait(30)
        self.log.close()


def _children(pid: int) -> list[int]:
    return [int(c) for task in Path(f"/proc/{pid}/task").iterdir() for c in (task / "children").read_text().split()]


def _alive(pid: int) -> bool:
    """Running, as opposed to gone or a zombie (nothing may reap orphans in a container)."""
    try:
        return "\tZ" not in Path(f"/proc/{pid}/status").read_text().split("State:")[1][:4]
    except FileNotFoundError:
        return False


def _post(server: Server, audio: bytes, **fields: str) -> dict:
    r = server.http.post("/api/takes", files={"audio": ("speech.wav", audio, "audio/wav")}, data=fields)
    assert r.status_code == 202, r.text
    return r.json()


def _wait(server: Server, take_id: str, statuses: set[str], timeout: float = 90) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        take = server.http.get(f"/api/takes/{take_id}").json()
        if take["status"] in statuses:
            return take
        time.sleep(0.05)
    raise AssertionError(f"take {take_id} never reached {statuses}")


def _cut_upload(server: Server, audio: bytes) -> None:
    """Send the headers and half the multipart body, then hang up."""
    boundary = "cutcutcut"
    body = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"audio\"; filename=\"a.wav\"\r\n\r\n").encode() + audio
    body += f"\r\n--{boundary}--\r\n".encode()
    head = (f"POST /api/takes HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: multipart/form-data; boundary={boundary}\r\n"
            f"Content-Length: {len(body)}\r\n\r\n").encode()
    with socket.create_connection(("127.0.0.1", server.port)) as s:
        s.sendall(head + body[: len(body) // 2])
        time.sleep(0.3)


def test_killed_mid_take_and_restarted(tmp_path):
    home = tmp_path / "home"
    log = tmp_path / "server.log"
    speech = espeak(SENTENCE)
    samples, rate = wav_samples(espeak(LONG_TEXT))
    long_speech = wav_bytes(samples, rate)

    server = Server(home, log)
    try:
        finished = _post(server, speech, transcript=SENTENCE, style="calm")
        assert _wait(server, finished["id"], {"done", "failed"})["status"] == "done"
        motion = server.http.get(f"/api/takes/{finished['id']}/motion").content
        bvh = server.http.get(f"/api/takes/{finished['id']}/bvh").text
        _cut_upload(server, speech)
        interrupted = _post(server, long_speech)
        _wait(server, interrupted["id"], {"running"})
        time.sleep(0.5)
        assert server.http.get(f"/api/takes/{interrupted['id']}").json()["status"] == "running"
        workers = _children(server.proc.pid)
        assert workers, "no worker process found"
    finally:
        server.stop(kill=True)
    # The worker processes die with the server: none may finish the take behind the restarted one's back.
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in workers)

    server = Server(home, log)
    try:
        takes = {t["id"]: t for t in server.http.get("/api/takes").json()["takes"]}
        assert set(takes) == {finished["id"], interrupted["id"]}  # the cut-off upload left no take
        done = takes[finished["id"]]
        assert done["status"] == "done" and done["style"] == "calm"
        again = server.http.get(f"/api/takes/{finished['id']}/motion")
        assert again.content == motion
        doc = json.loads(again.content)
        assert len(doc["frames"]) == done["frames"]
        assert parse_bvh(server.http.get(f"/api/takes/{finished['id']}/bvh").text).num_frames == done["frames"]
        assert server.http.get(f"/api/takes/{finished['id']}/bvh").text == bvh

        failed = takes[interrupted["id"]]
        assert failed["status"] == "failed" and failed["error"] == INTERRUPTED and failed["finished"]
        events = server.http.get(f"/api/takes/{interrupted['id']}/events").text
        assert events.startswith("event: failed\n") and INTERRUPTED in events
        assert server.http.get(f"/api/takes/{interrupted['id']}/motion").status_code == 409

        assert not list(home.rglob("*.tmp"))
        assert sorted(p.name for p in (home / "takes").iterdir()) == sorted(takes)
        assert sorted(p.name for p in (home / "takes" / interrupted["id"]).iterdir()) == ["audio.wav"]
        assert server.http.get("/api/health").json()["queue"]["running"] == 0
    finally:
        server.stop()
    assert "Traceback" not in log.read_text()


@pytest.mark.parametrize("damage", ["missing", "corrupt"])
def test_serve_with_a_bad_model_file_is_a_clear_error(tmp_path, damage):
    from gesticulate.paths import MODELS_DIR

    models = tmp_path / "models"
    for src in MODELS_DIR.rglob("*"):
        if src.is_file():
            (models / src.relative_to(MODELS_DIR)).parent.mkdir(parents=True, exist_ok=True)
            (models / src.relative_to(MODELS_DIR)).symlink_to(src)
    bad = models / "generator" / "denoiser.onnx"
    bad.unlink()
    if damage == "corrupt":
        bad.write_bytes(b"\x08\x07this is not an onnx model" * 10)
    env = {**os.environ, "GESTICULATE_MODELS": str(models), "GESTICULATE_HOME": str(tmp_path / "home")}
    r = subprocess.run([sys.executable, "-m", "gesticulate", "serve", "--port", str(_free_port())], env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert str(bad) in r.stderr and ("missing" if damage == "missing" else "unreadable") in r.stderr
    assert "Traceback" not in r.stderr and r.stderr.startswith("gesticulate: cannot start the server:")
