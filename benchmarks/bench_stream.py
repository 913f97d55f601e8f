"""Streamed takes, measured: first gesture after the upload, stalls of playback, total time against the batch run.

1. End to end: a server this script starts (127.0.0.1, a fresh GESTICULATE_HOME), one take of the
   speech uploaded, followed on `/api/takes/{id}/events?pieces=true`: when the POST was answered,
   when each piece arrived (and its frames), when the final event came. Playback is then
   simulated as the page plays (frontend/src/streamPlayer.ts: starts with the first piece, the
   audio as the clock, waits when less than its LOW_WATER_S is ahead, resumes once RESUME_S is):
   the stalls and the seconds waited.
2. In process, the same models, the same speech and seed, alternately: `Synthesizer.synthesize`
   (today's batch take: the page then shows the first gesture when all of it is made) and
   `synthesize_streamed` (first piece and total).

The machine is shared: the load average (`os.getloadavg`) is reported beside every figure.

Usage: python benchmarks/bench_stream.py [--wav speech.wav] [--seed 0] [--repeats 2] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import httpx

from gesticulate.audio.decode import DecodedAudio, decode_audio
from gesticulate.constants import FPS
from gesticulate.paths import REPO_ROOT, beat2_take, default_data_root
from gesticulate.pipeline import SynthesisRequest, Synthesizer
from gesticulate.pipeline.stream import synthesize_streamed

HOST = "127.0.0.1"
PLAYER_TS = REPO_ROOT / "frontend" / "src" / "streamPlayer.ts"


def page_constants() -> tuple[float, float]:
    """The page's buffer thresholds, read from its source (one definition)."""
    text = PLAYER_TS.read_text()
    values = [re.search(rf"export const {name} = ([0-9.]+);", text) for name in ("LOW_WATER_S", "RESUME_S")]
    if not all(values):
        raise SystemExit(f"LOW_WATER_S / RESUME_S not found in {PLAYER_TS}")
    low, resume = (float(m.group(1)) for m in values if m)
    return low, resume


def simulate_playback(arrivals: list[tuple[float, int]], total: int, low: float, resume: float) -> dict[str, Any]:
    """Play from the first piece's arrival at real time, waiting as the page's gate does.

    ``arrivals``: (seconds since the first piece, frames arrived by then), in order. Returns when the
    speech started, the waits after that (stalls), the seconds waited, and when playback ended
    (seconds after the first piece).
    """
    dt = 0.01
    # As the page: the first pose at once, the speech once ``resume`` of motion is in (not a stall).
    t_wall, t_play, waiting, stalls, waited = 0.0, 0.0, True, 0, 0.0
    started: float | None = None
    k = 0
    duration = total / FPS
    while t_play < duration - 1e-9:
        while k + 1 < len(arrivals) and arrivals[k + 1][0] <= t_wall:
            k += 1
        arrived = arrivals[k][1]
        ahead = arrived / FPS - t_play
        complete = arrived >= total
        must_wait = not complete and ahead < (resume if waiting else low)
        if must_wait and not waiting:
            stalls += 1
        waiting = must_wait
        if waiting:
            waited += dt if started is not None else 0.0
        else:
            started = t_wall if started is None else started
            t_play += dt
        t_wall += dt
        if t_wall > 10 * duration + 600:
            break
    return {"speech_starts_s": round(started or 0.0, 2), "stalls": stalls, "waited_s": round(waited, 2),
            "played_until_s": round(t_wall, 2)}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def end_to_end(wav: bytes, seed: int) -> dict[str, Any]:
    port = _free_port()
    url = f"http://{HOST}:{port}"
    with tempfile.TemporaryDirectory(prefix="gesticulate-stream-") as home:
        env = {**os.environ, "GESTICULATE_HOME": home}
        log = Path(home) / "server.log"
        with log.open("wb") as log_file:
            server = subprocess.Popen([sys.executable, "-m", "gesticulate", "serve", "--host", HOST, "--port", str(port)],
                                      env=env, stdout=log_file, stderr=subprocess.STDOUT)
            try:
                started = time.monotonic()
                while True:
                    if server.poll() is not None or time.monotonic() - started > 240:
                        raise SystemExit(f"the server did not start:\n{log.read_text()}")
                    try:
                        httpx.get(f"{url}/api/health", timeout=2)
                        break
                    except httpx.TransportError:
                        time.sleep(0.2)
                load_before = load()
                t_post = time.monotonic()
                r = httpx.post(f"{url}/api/takes", files={"audio": ("speech.wav", wav, "audio/wav")},
                               data={"seed": str(seed)}, timeout=120)
                t_answered = time.monotonic()
                r.raise_for_status()
                take_id = r.json()["id"]
                pieces: list[tuple[float, int, int]] = []  # (arrival, start, frames)
                final: dict[str, Any] = {}
                t_final = 0.0
                with httpx.stream("GET", f"{url}/api/takes/{take_id}/events?pieces=true", timeout=600) as stream:
                    name = ""
                    for line in stream.iter_lines():
                        if line.startswith("event: "):
                            name = line[7:]
                        elif line.startswith("data: "):
                            if name == "piece":
                                doc = json.loads(line[6:])
                                pieces.append((time.monotonic(), int(doc["start"]), len(doc["frames"])))
                            elif name in ("done", "failed"):
                                final, t_final = json.loads(line[6:]), time.monotonic()
                load_after = load()
            finally:
                server.terminate()
                server.wait(30)
    if final.get("status") != "done" or not pieces:
        raise SystemExit(f"the take did not stream to the end: {final}")
    total = int(final["frames"])
    arrivals = [(t - pieces[0][0], start + n) for t, start, n in pieces]
    low, resume = page_constants()
    return {
        "take_frames": total, "pieces": len(pieces), "frames_streamed": sum(n for _, _, n in pieces),
        "post_answered_s": round(t_answered - t_post, 3),
        "first_piece_after_answer_s": round(pieces[0][0] - t_answered, 3),
        "first_piece_seconds_of_motion": round(pieces[0][2] / FPS, 2),
        "done_after_answer_s": round(t_final - t_answered, 3),
        "server_timings": final.get("timings", {}),
        "playback": simulate_playback(arrivals, total, low, resume), "page_thresholds_s": [low, resume],
        "load_before": load_before, "load_after": load_after,
    }


def stream_once(synth: Synthesizer, audio: DecodedAudio, request: SynthesisRequest) -> tuple[float, float]:
    """Seconds to the first piece and to the finished take of one streamed run."""
    t0 = time.perf_counter()
    arrivals: list[float] = []
    synthesize_streamed(synth, audio, request, lambda _: arrivals.append(time.perf_counter() - t0))
    return arrivals[0], time.perf_counter() - t0


def in_process(wav: bytes, seed: int, repeats: int, threads: int) -> dict[str, Any]:
    synth = Synthesizer.load(threads=threads)
    audio = decode_audio(wav)
    request = SynthesisRequest(seed=seed)
    # A first short take pays the lazy first uses (as the server's warm-up does), measured apart.
    synth.synthesize(replace(audio, samples=audio.samples[: 3 * audio.sample_rate]), request)
    runs: list[dict[str, Any]] = []
    for i in range(repeats):
        order = ("batch", "stream") if i % 2 == 0 else ("stream", "batch")
        for kind in order:
            before = load()
            t0 = time.perf_counter()
            if kind == "batch":
                synth.synthesize(audio, request)
                row = {"kind": kind, "total_s": round(time.perf_counter() - t0, 2)}
            else:
                first, total = stream_once(synth, audio, request)
                row = {"kind": kind, "first_piece_s": round(first, 2), "total_s": round(total, 2)}
            runs.append({**row, "load_before": before, "load_after": load()})
            print(json.dumps(runs[-1]), flush=True)
    return {"audio_s": round(audio.duration, 2), "threads": threads, "runs": runs}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--wav", type=Path, help="speech (default: the BEAT2 take's 64 s wav from the data folder)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=2, help="batch/stream pairs in process")
    ap.add_argument("--skip-server", action="store_true")
    # The server's default: the CPUs shared by its two worker processes.
    ap.add_argument("--threads", type=int, default=max(1, (os.cpu_count() or 2) // 2), help="in-process threads")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    path = args.wav or beat2_take(default_data_root(), ".wav")
    wav = path.read_bytes()
    figures: dict[str, Any] = {"speech": str(path), "cpus": os.cpu_count()}
    if not args.skip_server:
        figures["end_to_end"] = end_to_end(wav, args.seed)
        print(json.dumps(figures["end_to_end"], indent=1), flush=True)
    figures["in_process"] = in_process(wav, args.seed, args.repeats, args.threads)
    if args.json:
        args.json.write_text(json.dumps(figures, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
