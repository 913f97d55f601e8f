"""Load test of the takes API: 16 takes of 30 s speech, 4 at a time, against a server this script starts.

Loopback only and bounded: the server listens on 127.0.0.1, the run stops after --takes takes or
--timeout seconds, whichever comes first, and the server is stopped at the end. The speech is
espeak-ng sentences joined to --seconds (each take a different order). Reports completions, take
latency (POST to the final SSE event) p50/p95, /api/health latency during the run, and peak memory:
the server's VmHWM from /proc/<pid>/status, and the peak of server + recognition subprocesses' RSS
sampled every 0.2 s.

Usage: python benchmarks/load_takes.py [--takes 16] [--concurrency 4] [--seconds 30] [--workers N] [--json out.json]
"""

from __future__ import annotations

import argparse
import io
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import wave
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import numpy as np

HOST = "127.0.0.1"
SENTENCES = [
    "Good morning, and welcome to the exhibition about how people talk with their hands.",
    "When we speak, our arms and fingers often tell the story before the words arrive.",
    "Try raising your voice a little, and see how the figure follows along with you.",
    "This gallery shows gestures from many countries and from many centuries.",
    "Some gestures mean the same thing everywhere, while others change from town to town.",
    "Point at the screen, count to three, and then wave goodbye to your new friend.",
    "Thank you for visiting, and please come back again soon with your family.",
    "The museum closes at six, but the garden is open until the sun goes down.",
]


def _espeak(text: str) -> tuple[np.ndarray, int]:
    data = subprocess.run(["espeak-ng", "--stdout", text], check=True, capture_output=True).stdout
    with wave.open(io.BytesIO(data)) as w:
        rate = w.getframerate()
        pcm = np.frombuffer(w.readframes(w.getnframes()), "<i2")
    return pcm, rate


def speech_takes(count: int, seconds: float) -> list[bytes]:
    """`count` WAVs of exactly `seconds` s, each the sentences in another order (with short pauses)."""
    spoken = [_espeak(s) for s in SENTENCES]
    rate = spoken[0][1]
    pause = np.zeros(int(0.3 * rate), "<i2")
    n = int(seconds * rate)
    out = []
    for i in range(count):
        order = np.random.default_rng(i).permutation(len(spoken))
        parts: list[np.ndarray] = []
        while sum(len(p) for p in parts) < n:
            for j in order:
                parts += [spoken[j][0], pause]
        pcm = np.concatenate(parts)[:n]
        buf = io.BytesIO()
        with wave.open(buf, "wb") as w:
            w.setnchannels(1)
            w.setsampwidth(2)
            w.setframerate(rate)
            w.writeframes(pcm.tobytes())
        out.append(buf.getvalue())
    return out


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def _rss_kb(pid: int) -> int:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except (FileNotFoundError, ProcessLookupError):
        pass
    return 0


def _hwm_kb(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    return 0


def _children(pid: int) -> list[int]:
    """Every descendant of `pid` (the recognition worker processes)."""
    kids: list[int] = []
    pending = [pid]
    while pending:
        p = pending.pop()
        try:
            for task in Path(f"/proc/{p}/task").iterdir():
                text = (task / "children").read_text().split()
                kids += [int(c) for c in text]
                pending += [int(c) for c in text]
        except (FileNotFoundError, ProcessLookupError):
            continue
    return kids


@dataclass
class Run:
    latencies: list[float] = field(default_factory=list)
    timings: list[dict[str, float]] = field(default_factory=list)  # per done take, seconds per stage
    done: int = 0
    failed: list[str] = field(default_factory=list)
    busy_retries: int = 0
    health_ms: list[float] = field(default_factory=list)
    health_errors: list[str] = field(default_factory=list)
    peak_total_kb: int = 0
    lock: threading.Lock = field(default_factory=threading.Lock)


def _one_take(url: str, audio: bytes, deadline: float, run: Run) -> None:
    with httpx.Client(base_url=url, timeout=max(1.0, deadline - time.monotonic())) as http:
        t0 = time.monotonic()
        while True:
            r = http.post("/api/takes", files={"audio": ("speech.wav", audio, "audio/wav")}, data={"style": "excited"})
            if r.status_code != 503 or time.monotonic() > deadline:
                break
            with run.lock:
                run.busy_retries += 1
            time.sleep(float(r.headers.get("retry-after", "1")))
        if r.status_code != 202:
            with run.lock:
                run.failed.append(f"POST {r.status_code}: {r.text[:200]}")
            return
        take_id = r.json()["id"]
        final, data = None, {}
        with http.stream("GET", f"/api/takes/{take_id}/events") as events:
            for line in events.iter_lines():
                if line.startswith("event: ") and line[7:] in ("done", "failed"):
                    final = line[7:]
                if final and line.startswith("data: "):
                    data = json.loads(line[6:])
                    break
                if time.monotonic() > deadline:
                    break
        with run.lock:
            if final == "done":
                run.done += 1
                run.latencies.append(time.monotonic() - t0)
                run.timings.append(data.get("timings", {}))
            else:
                run.failed.append(f"{take_id}: {final or 'no final event'} {data.get('error') if final else ''}")


def _watch(url: str, pid: int, stop: threading.Event, run: Run) -> None:
    """Health latency every 0.1 s and memory every 0.2 s while the takes run."""
    with httpx.Client(base_url=url, timeout=10) as http:
        tick = 0
        while not stop.is_set():
            t0 = time.perf_counter()
            try:
                http.get("/api/health").raise_for_status()
                run.health_ms.append(1000 * (time.perf_counter() - t0))
            except httpx.HTTPError as err:
                run.health_errors.append(f"{time.perf_counter() - t0:.2f} s: {type(err).__name__}: {err}")
            if tick % 2 == 0:
                total = _rss_kb(pid) + sum(_rss_kb(c) for c in _children(pid))
                run.peak_total_kb = max(run.peak_total_kb, total)
            tick += 1
            stop.wait(0.1)


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--takes", type=int, default=16)
    ap.add_argument("--concurrency", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=30.0, help="speech per take")
    ap.add_argument("--workers", type=int, help="server workers (default: the server's)")
    ap.add_argument("--timeout", type=float, default=1200.0, help="stop the whole run after this many seconds")
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args()
    if not 1 <= args.takes <= 64 or not 1 <= args.concurrency <= 16 or not 0 < args.seconds <= 300:
        ap.error("bounded on purpose: 1-64 takes, 1-16 at a time, up to 300 s each")

    audio = speech_takes(args.takes, args.seconds)
    port = _free_port()
    url = f"http://{HOST}:{port}"
    with tempfile.TemporaryDirectory(prefix="gesticulate-load-") as home:
        env = {**os.environ, "GESTICULATE_HOME": home, "GESTICULATE_QUEUE_SIZE": str(args.takes)}
        if args.workers:
            env["GESTICULATE_WORKERS"] = str(args.workers)
        log = Path(home) / "server.log"
        with log.open("wb") as log_file:
            server = subprocess.Popen([sys.executable, "-m", "gesticulate", "serve", "--host", HOST, "--port", str(port)],
                                      env=env, stdout=log_file, stderr=subprocess.STDOUT)
            try:
                started = time.monotonic()
                while True:
                    if server.poll() is not None or time.monotonic() - started > 180:
                        raise SystemExit(f"the server did not start:\n{log.read_text()}")
                    try:
                        health = httpx.get(f"{url}/api/health", timeout=2).json()
                        break
                    except httpx.TransportError:
                        time.sleep(0.2)
                run = Run()
                stop = threading.Event()
                watcher = threading.Thread(target=_watch, args=(url, server.pid, stop, run), daemon=True)
                watcher.start()
                t0 = time.monotonic()
                deadline = t0 + args.timeout
                with ThreadPoolExecutor(args.concurrency) as pool:
                    for f in [pool.submit(_one_take, url, a, deadline, run) for a in audio]:
                        f.result()
                wall = time.monotonic() - t0
                stop.set()
                watcher.join()
                hwm_kb = _hwm_kb(server.pid)
            finally:
                server.terminate()
                server.wait(30)

    figures = {
        "takes": args.takes, "concurrency": args.concurrency, "speech_s": args.seconds,
        # The health's capacity is workers + the queue size set above.
        "workers": health["queue"]["capacity"] - args.takes, "completed": run.done, "failed": run.failed,
        "busy_retries": run.busy_retries, "wall_s": round(wall, 1),
        "latency_p50_s": round(_percentile(run.latencies, 0.5), 1) if run.latencies else None,
        "latency_p95_s": round(_percentile(run.latencies, 0.95), 1) if run.latencies else None,
        "latency_max_s": round(max(run.latencies), 1) if run.latencies else None,
        "speech_s_per_wall_s": round(run.done * args.seconds / wall, 2),
        "health_p50_ms": round(statistics.median(run.health_ms), 1), "health_p95_ms": round(_percentile(run.health_ms, 0.95), 1),
        "health_max_ms": round(max(run.health_ms), 1), "health_samples": len(run.health_ms),
        "health_over_100ms": sum(ms > 100 for ms in run.health_ms), "health_errors": run.health_errors,
        "server_vmhwm_mb": round(hwm_kb / 1024), "peak_total_rss_mb": round(run.peak_total_kb / 1024),
        "cpus": os.cpu_count(),
        "mean_stage_s": {k: round(statistics.mean(t.get(k, 0.0) for t in run.timings), 2)
                         for k in (run.timings[0] if run.timings else {})},
    }
    print(f"{figures['completed']}/{args.takes} takes of {args.seconds:g} s speech completed, {args.concurrency} at a time, "
          f"{figures['workers']} workers, {os.cpu_count()} CPUs, in {figures['wall_s']} s"
          f" ({figures['speech_s_per_wall_s']} s of speech per second)")
    print(f"take latency (POST to final event): p50 {figures['latency_p50_s']} s, p95 {figures['latency_p95_s']} s, "
          f"max {figures['latency_max_s']} s; 503 retries {run.busy_retries}")
    print(f"/api/health during the run: p50 {figures['health_p50_ms']} ms, p95 {figures['health_p95_ms']} ms, "
          f"max {figures['health_max_ms']} ms ({len(run.health_ms)} samples, {figures['health_over_100ms']} over 100 ms)")
    print(f"peak memory: server VmHWM {figures['server_vmhwm_mb']} MB; server + recognition subprocesses "
          f"{figures['peak_total_rss_mb']} MB (RSS sampled every 0.2 s)")
    print("mean seconds per stage of a take (in its worker): "
          + ", ".join(f"{k} {v}" for k, v in figures["mean_stage_s"].items()))
    for failure in run.failed:
        print(f"failed: {failure}")
    for error in run.health_errors:
        print(f"health request failed after {error}")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0 if run.done == args.takes else 1


if __name__ == "__main__":
    raise SystemExit(main())
