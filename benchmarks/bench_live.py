"""Live mode, measured: N sessions at once over real WebSockets against a server this script starts.

Each session sends real speech (espeak-ng sentences, or the BEAT2 take with ``--beat2``) at real-time
pace in 40 ms messages, as the page's AudioWorklet does, and notes when it sent each message and
when each frames message came back. Per session:

- delay: for every frame k, from sending the sample at k / fps to receiving the frame (the server's
  part of the page's budget; the page adds its own playback delay, docs/LIVE.md): p50, p90, p99, max;
- whether it falls behind: the p90 of the last third of the session against the first third, and the
  frames that never came (dropped past their deadline) or came after the page's deadline (delaySeconds);
- words: how many, and how long after their end they arrived.

Beside them, a thread asks GET /api/health every 0.25 s: p50/p95/max in the same run. With
``--soak`` one run lasts that many seconds (speech looped) and the server's and live process's
memory (RSS) is sampled every 10 s. The machine is shared: the load average is printed at the start
and end of each run, and the CPU time other processes took in it.

``--quality`` instead runs the engine in this process (no server, draws as soon as frames are ready)
on the speech for each DDIM step count of ``--quality-steps``, 3 seeds each, beside the batch take
of the same speech (the model's 20 steps): seconds per draw, and the motion's wrist speed,
amplitude, acceleration (jitter shows there first) and speech energy-wrist speed correlation
(``evaluation.generator_metrics``): what fewer steps cost the motion.

Usage: python benchmarks/bench_live.py [--sessions 1 4] [--seconds 40] [--soak 600] [--beat2] [--json out.json]
       [--delay 1.3] [--steps 8] [--quality --quality-steps 20 8 6]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from websockets.asyncio.client import connect

from gesticulate.audio.decode import decode_audio
from gesticulate.constants import FPS
from gesticulate.paths import beat2_take, default_data_root

HOST = "127.0.0.1"
RATE = 16000
CHUNK = 640  # samples per message: 40 ms
TEXT = ("Hello everyone, and thank you for coming today. I want to show you something really big. "
        "Over here on the left we have the old design, and over there on the right the new one. "
        "Let me count the reasons: one, two, three. First, it is much faster. Second, it is smaller. "
        "And third, nobody else has done it before. So please, raise your hand if you have a question. "
        "I am very happy to see all of you here, and I hope you enjoy the rest of the day. ")


def speech(seconds: float, beat2: bool) -> np.ndarray:
    """Float 16 kHz mono speech at least ``seconds`` long (looped)."""
    if beat2:
        wav = beat2_take(default_data_root(), ".wav")
        if not wav.is_file():
            raise SystemExit(f"no BEAT2 take at {wav}")
        x = decode_audio(wav).samples
    else:
        wav = subprocess.run(["espeak-ng", "--stdout", "-v", "en-us", "-s", "160", TEXT], check=True,
                             capture_output=True).stdout
        x = decode_audio(wav).samples
    reps = int(np.ceil(seconds * RATE / len(x)))
    return np.tile(x, reps)[: int(seconds * RATE)]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


def rss_mb(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return float("nan")


def children(pid: int, only_live: bool = True) -> list[int]:
    try:
        out = subprocess.run(["ps", "-o", "pid=,args=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    except OSError:
        return []
    return [int(line.split()[0]) for line in out.splitlines() if not only_live or "live_process" in line]


def busy_seconds() -> float:
    """CPU seconds the whole machine has been busy (all but idle and iowait) since boot."""
    fields = [int(x) for x in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    return (sum(fields) - fields[3] - fields[4]) / os.sysconf("SC_CLK_TCK")


def cpu_seconds(pids: list[int]) -> float:
    """User + system CPU seconds of these processes (their threads included)."""
    total = 0
    for pid in pids:
        with contextlib.suppress(OSError, IndexError, ValueError):
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += int(fields[11]) + int(fields[12])
    return total / os.sysconf("SC_CLK_TCK")


async def session(url: str, samples: np.ndarray, start_after: float, style: str, out: dict[str, Any]) -> None:
    await asyncio.sleep(start_after)
    pcm = (np.clip(samples, -1, 1) * 32767).astype("<i2").tobytes()
    sent: list[float] = []
    frames: dict[int, float] = {}
    words: list[tuple[float, float]] = []  # (end in session seconds, arrival - first send)
    async with connect(url, max_size=None, open_timeout=300) as ws:
        await ws.send(json.dumps({"type": "start", "sampleRate": RATE, "format": "s16le", "style": style, "seed": 0,
                                  "save": True}))
        ready = json.loads(await ws.recv())
        out["ready"] = {k: v for k, v in ready.items() if k != "joints"}
        done = asyncio.Event()

        async def reader() -> None:
            async for raw in ws:
                msg = json.loads(raw)
                now = time.monotonic()
                if msg["type"] == "frames":
                    for k in range(msg["start"], msg["start"] + len(msg["frames"])):
                        frames[k] = now
                elif msg["type"] == "words":
                    words.extend((w["end"], now) for w in msg["words"])
                elif msg["type"] == "segments":
                    out["segments"] = out.get("segments", 0) + len(msg["segments"])
                elif msg["type"] == "take":
                    out["take"] = msg["id"]
                elif msg["type"] == "error":
                    out["error"] = msg
            out["close"] = ws.close_code
            done.set()

        task = asyncio.create_task(reader())
        t0 = time.monotonic()
        for i in range(0, len(pcm), CHUNK * 2):
            wait = t0 + i / 2 / RATE - time.monotonic()
            if wait > 0:
                await asyncio.sleep(wait)
            sent.append(time.monotonic())
            await ws.send(pcm[i : i + CHUNK * 2])
        await ws.send(json.dumps({"type": "stop"}))
        stop_sent = time.monotonic()
        await asyncio.wait_for(done.wait(), 120)
        out["stop_to_close_s"] = round(time.monotonic() - stop_sent, 3)
        await task
    delay_s = float(ready["delaySeconds"])
    n_frames = int(np.ceil(len(samples) / RATE * FPS - 1e-6))
    delays, late = [], 0
    for k in range(n_frames):
        if k not in frames:
            continue
        chunk = min(len(sent) - 1, int(k / FPS * RATE) // CHUNK)
        d = frames[k] - sent[chunk]
        delays.append(d)
        late += d > delay_s
    d = np.array(delays)
    third = max(1, len(d) // 3)
    out.update(frames=len(frames), expected=n_frames, missing=n_frames - len([k for k in frames if k < n_frames]),
               late=int(late), delay=_stats(d), delay_first_third_p90=round(float(np.percentile(d[:third], 90)), 3),
               delay_last_third_p90=round(float(np.percentile(d[-third:], 90)), 3),
               words=len(words), word_lag=_stats(np.array([a - sent[0] - e for e, a in words])) if words else None)


def _stats(x: np.ndarray) -> dict[str, float]:
    if len(x) == 0:
        return {}
    return {"p50": round(float(np.percentile(x, 50)), 3), "p90": round(float(np.percentile(x, 90)), 3),
            "p99": round(float(np.percentile(x, 99)), 3), "max": round(float(x.max()), 3)}


def health_poller(base: str, stop: threading.Event, times: list[float]) -> None:
    with httpx.Client(base_url=base, timeout=10) as client:
        while not stop.is_set():
            t = time.perf_counter()
            client.get("/api/health").raise_for_status()
            times.append(time.perf_counter() - t)
            stop.wait(0.25)


def run(base: str, server_pid: int, n: int, seconds: float, beat2: bool, soak: bool) -> dict[str, Any]:
    samples = speech(seconds, beat2)
    results: list[dict[str, Any]] = [{} for _ in range(n)]
    health: list[float] = []
    rss: list[dict[str, float]] = []
    stop = threading.Event()
    poller = threading.Thread(target=health_poller, args=(base, stop, health), daemon=True)
    own = [os.getpid(), server_pid, *children(server_pid, only_live=False)]
    load0, busy0, own0, t0 = os.getloadavg(), busy_seconds(), cpu_seconds(own), time.monotonic()

    def sample_rss() -> None:
        while not stop.wait(10.0 if soak else 2.0):
            live = children(server_pid)
            rss.append({"t": round(time.monotonic() - t0, 1), "server": round(rss_mb(server_pid), 1),
                        "live": round(sum(rss_mb(p) for p in live), 1)})

    sampler = threading.Thread(target=sample_rss, daemon=True)
    poller.start()
    sampler.start()

    async def all_sessions() -> None:
        url = base.replace("http", "ws") + "/api/live"
        await asyncio.gather(*(session(url, np.roll(samples, i * RATE * 3), i * 0.37, "excited", results[i])
                               for i in range(n)))

    asyncio.run(all_sessions())
    stop.set()
    poller.join()
    sampler.join()
    wall = time.monotonic() - t0
    ours = cpu_seconds(own) - own0
    others = busy_seconds() - busy0 - ours
    h = np.array(health)
    return {"sessions": n, "seconds": seconds, "wall_s": round(wall, 1), "per_session": results,
            "health_ms": {k: round(v * 1000, 1) for k, v in _stats(h).items()} | {"n": len(h)},
            "load_start": [round(x, 2) for x in load0], "load_end": [round(x, 2) for x in os.getloadavg()],
            "cpu_cores_ours": round(ours / wall, 2), "cpu_cores_others": round(others / wall, 2), "rss_mb": rss}


def quality(samples: np.ndarray, steps_list: list[int], seeds: int = 3) -> list[dict[str, Any]]:
    from gesticulate.audio.decode import DecodedAudio
    from gesticulate.audio.features import audio_features, energy
    from gesticulate.evaluation.generator_metrics import energy_speed_correlation, wrist_acceleration, wrist_stats
    from gesticulate.motion.motion import Motion
    from gesticulate.pipeline import SynthesisRequest, Synthesizer
    from gesticulate.pipeline.live import LiveConfig, LiveRequest, LiveSession

    synth = Synthesizer.load(threads=2)
    log_energy = energy(audio_features(samples, RATE, FPS))
    pcm = (np.clip(samples, -1, 1) * 32767).astype("<i2").tobytes()

    def scores(motion: Motion) -> dict[str, float]:
        pos = motion.positions()
        speed, amplitude = wrist_stats(pos)
        return {"wrist_speed": speed, "wrist_amplitude": amplitude, "wrist_accel": wrist_acceleration(pos),
                "energy_speed_r": energy_speed_correlation(log_energy, pos)}

    rows = []
    batch = [scores(synth.synthesize(DecodedAudio(samples, RATE, "wav", "pcm_s16le", RATE, 1),
                                     SynthesisRequest("excited", seed=seed)).motion) for seed in range(seeds)]
    rows.append({"run": "batch take, 20 steps", **{k: round(float(np.mean([b[k] for b in batch])), 3) for k in batch[0]}})
    for steps in steps_list:
        got, draw_s = [], []
        for seed in range(seeds):
            session = LiveSession(synth, LiveRequest("excited", seed, False), LiveConfig(steps=steps))
            parts = []
            for i in range(0, len(pcm), CHUNK * 2 * 10):
                session.feed(pcm[i : i + CHUNK * 2 * 10])
                while session.can_draw():
                    drawn = session.draw()
                    if drawn is not None:
                        parts.append(drawn.motion)
            session.stopping = True
            while session.can_draw():
                drawn = session.draw()
                if drawn is not None:
                    parts.append(drawn.motion)
            motion = Motion(parts[0].skeleton, FPS, np.concatenate([p.root_positions for p in parts]),
                            np.concatenate([p.rotations for p in parts]), {})
            got.append(scores(motion))
            draw_s.append(session.timings["sample"] / session.timings["draws"])
        rows.append({"run": f"live, {steps} steps", "sample_s_per_draw": round(float(np.mean(draw_s)), 3),
                     **{k: round(float(np.mean([g[k] for g in got])), 3) for k in got[0]}})
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sessions", type=int, nargs="+", default=[1, 4])
    ap.add_argument("--seconds", type=float, default=40.0)
    ap.add_argument("--soak", type=float, default=0.0, help="one session of this many seconds, memory sampled")
    ap.add_argument("--beat2", action="store_true", help="the BEAT2 take's speech instead of espeak-ng")
    ap.add_argument("--delay", type=float, help="GESTICULATE_LIVE_DELAY for the server")
    ap.add_argument("--steps", type=int, help="GESTICULATE_LIVE_STEPS for the server")
    ap.add_argument("--quality", action="store_true", help="motion statistics per DDIM step count, in process")
    ap.add_argument("--quality-steps", type=int, nargs="+", default=[20, 8, 6])
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    if args.quality:
        load0 = os.getloadavg()
        rows = quality(speech(args.seconds, args.beat2), args.quality_steps)
        print(f"load {[round(x, 2) for x in load0]} -> {[round(x, 2) for x in os.getloadavg()]}")
        for row in rows:
            print(row)
        if args.json:
            args.json.write_text(json.dumps({"quality": rows}, indent=1))
        return 0
    port = _free_port()
    base = f"http://{HOST}:{port}"
    report: dict[str, Any] = {"runs": []}
    with tempfile.TemporaryDirectory() as home:
        env = {**os.environ, "GESTICULATE_HOME": home, "GESTICULATE_LIVE_PRELOAD": "1", "GESTICULATE_WORKERS": "1",
               "GESTICULATE_LIVE_SESSIONS": str(max(args.sessions)),
               "GESTICULATE_LIVE_MAX_SECONDS": str(max(args.seconds, args.soak) + 30)}
        if args.delay:
            env["GESTICULATE_LIVE_DELAY"] = str(args.delay)
        if args.steps:
            env["GESTICULATE_LIVE_STEPS"] = str(args.steps)
        log = (Path(home) / "server.log").open("w")
        server = subprocess.Popen([sys.executable, "-m", "gesticulate", "serve", "--host", HOST, "--port", str(port)],
                                  env=env, stdout=log, stderr=subprocess.STDOUT)
        try:
            started = time.monotonic()
            while True:
                if server.poll() is not None or time.monotonic() - started > 300:
                    raise SystemExit(f"the server did not start:\n{(Path(home) / 'server.log').read_text()}")
                with contextlib.suppress(httpx.TransportError):
                    if httpx.get(base + "/api/health", timeout=2).status_code == 200 and children(server.pid):
                        break
                time.sleep(0.5)
            # The live process loads its models at start-up (PRELOAD): one short session waits for it.
            run(base, server.pid, 1, 2.0, args.beat2, False)
            if args.soak:
                report["runs"].append(run(base, server.pid, 1, args.soak, args.beat2, True))
            else:
                for n in args.sessions:
                    report["runs"].append(run(base, server.pid, n, args.seconds, args.beat2, False))
        finally:
            server.terminate()
            server.wait(30)
    for r in report["runs"]:
        print(f"\n{r['sessions']} session(s), {r['seconds']:g} s each; load {r['load_start']} -> {r['load_end']}; "
              f"CPU cores used by the server, live process and this client {r['cpu_cores_ours']}, by everything else "
              f"{r['cpu_cores_others']}; /api/health ms {r['health_ms']}")
        for i, s in enumerate(r["per_session"]):
            print(f"  session {i}: delay {s.get('delay')} first/last third p90 {s.get('delay_first_third_p90')}/"
                  f"{s.get('delay_last_third_p90')}; frames {s.get('frames')}/{s.get('expected')} missing {s.get('missing')} "
                  f"late {s.get('late')}; words {s.get('words')} lag {s.get('word_lag')}; units {s.get('segments', 0)}; "
                  f"close {s.get('close')} "
                  f"take {'yes' if s.get('take') else 'no'} stop->close {s.get('stop_to_close_s')} s")
        if r["rss_mb"]:
            print(f"  rss MB (t, server, live): first {r['rss_mb'][0]} last {r['rss_mb'][-1]} "
                  f"max live {max(x['live'] for x in r['rss_mb'])}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
