"""``gesticulate bench``: the pipeline end to end on real speech, each case in a fresh process.

Cases: the speech with recognition (the batch run, ``Synthesizer.synthesize``, and the streamed
run the server makes, ``pipeline.stream``, where recognition overlaps drawing), the speech with
its transcript given (forced alignment), and a long input made by repeating the speech (scaling,
memory). Each runs in its own Python
process so that its peak memory (its own and its recogniser workers') is its alone; the
models are loaded before the clock starts, as a server has them loaded ("warm"). The cold
case is what a user of the command line waits for: `gesticulate synth` in a fresh process,
imports and model loading included, against the warm time of the same speech.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import wave
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gesticulate.paths import beat2_take, default_data_root

if TYPE_CHECKING:
    from gesticulate.transcript.engines import AsrConfig


def _write_wav(path: Path, samples: np.ndarray, rate: int) -> None:
    pcm = (np.clip(samples, -1.0, 1.0) * 32767).astype("<i2")
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(pcm.tobytes())


def run_case(speech: Path, transcript: str | None, threads: int, streamed: bool = False) -> dict[str, Any]:
    """One synthesis, timed; runs in the calling process. ``streamed``: as the server makes takes (pipeline.stream)."""
    from gesticulate.audio.decode import decode_audio
    from gesticulate.pipeline import SynthesisRequest, Synthesizer
    from gesticulate.pipeline.stream import drawing_threads, synthesize_streamed
    from gesticulate.transcript.engines import AsrConfig

    t0 = time.perf_counter()
    # As the command line loads them: a streamed take leaves Whisper a core of its own.
    synthesizer = Synthesizer.load(threads=drawing_threads(threads) if streamed else threads,
                                   asr=AsrConfig.from_env(threads=threads))
    load_s = time.perf_counter() - t0
    data = speech.read_bytes()
    request = SynthesisRequest(style="", transcript=transcript, seed=0)
    t0 = time.perf_counter()
    if streamed:
        audio = decode_audio(data)
        result = synthesize_streamed(synthesizer, audio, request, lambda piece: None,
                                     timings={"decode": time.perf_counter() - t0})
    else:
        result = synthesizer.synthesize_file(data, request)
    total = time.perf_counter() - t0
    self_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    child_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return {
        "audio_s": round(result.audio.duration, 2), "total_s": round(total, 2),
        "real_time_factor": round(total / result.audio.duration, 3), "load_s": round(load_s, 2),
        "stages_s": {k: round(v, 2) for k, v in result.timings.items()},
        "peak_rss_mb": round(self_kb / 1024, 1), "peak_worker_rss_mb": round(child_kb / 1024, 1),
        "frames": result.motion.num_frames, "words": len(result.words), "placements": len(result.placements),
    }


def _asr_env(asr: AsrConfig | None) -> dict[str, str]:
    """The environment that makes a child process load the recogniser `asr` names."""
    env = dict(os.environ)
    if asr is not None:
        env["GESTICULATE_ASR"] = asr.engine
        if asr.whisper.model_dir is not None:
            env["GESTICULATE_ASR_MODEL"] = str(asr.whisper.model_dir)
    return env


def cold_cli(speech: Path, threads: int, env: dict[str, str]) -> float:
    """Seconds from starting `gesticulate synth` in a fresh process to its exit (imports, loading, one take)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "gesticulate", "synth", str(speech), "-o", str(Path(tmp) / "out.bvh"),
               "--threads", str(threads)]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False, env=env)
        took = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"gesticulate synth failed: {proc.stderr.strip()[-2000:]}")
    return took


def _in_subprocess(speech: Path, transcript: str | None, threads: int, env: dict[str, str],
                   streamed: bool = False) -> dict[str, Any]:
    cmd = [sys.executable, "-m", "gesticulate.pipeline.bench", str(speech), str(threads), "streamed" if streamed else "batch"]
    proc = subprocess.run(cmd, input=transcript or "", capture_output=True, text=True, check=False, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"bench case failed: {proc.stderr.strip()[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def median_run(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The run of the median total time (the lower one of an even count), with every run's total beside it."""
    ranked = sorted(runs, key=lambda r: r["total_s"])
    return {**ranked[(len(ranked) - 1) // 2], "runs_s": [r["total_s"] for r in runs]}


def run_bench(speech: Path | None = None, long_minutes: float = 10.0, threads: int = 2,
              asr: AsrConfig | None = None, repeats: int = 1) -> dict[str, Any]:
    """Each case once, or the recognised, streamed and cold cases ``repeats`` times (their medians reported)."""
    from gesticulate.audio.decode import decode_audio
    from gesticulate.transcript.textgrid import read_textgrid

    transcript = None
    if speech is None:
        speech = beat2_take(default_data_root(), ".wav")
        if not speech.is_file():
            raise FileNotFoundError(f"no speech given and {speech} is missing (set GESTICULATE_DATA or pass a file)")
        transcript = " ".join(w.text for w in read_textgrid(beat2_take(default_data_root(), ".TextGrid")))
    env = _asr_env(asr)
    report: dict[str, Any] = {"speech": str(speech), "threads": threads, "cpus": _cpus(),
                              "asr": env.get("GESTICULATE_ASR", "whisper")}
    # The rounds alternate the cases, so a slower spell of a shared host falls on all of them alike.
    batch, streamed, cold = [], [], []
    for _ in range(max(1, repeats)):
        batch.append(_in_subprocess(speech, None, threads, env))
        streamed.append(_in_subprocess(speech, None, threads, env, streamed=True))
        cold.append(cold_cli(speech, threads, env))
    report["repeats"] = max(1, repeats)
    report["recognised"], report["streamed"] = median_run(batch), median_run(streamed)
    # `gesticulate synth` makes its take streamed: its warm time is the streamed case's.
    cold_s = sorted(cold)[(len(cold) - 1) // 2]  # the same median as median_run's
    report["cold_cli"] = {"total_s": round(cold_s, 2), "runs_s": [round(c, 2) for c in cold],
                          "vs_warm": round(cold_s / report["streamed"]["total_s"], 2)}
    if transcript:
        report["transcript_given"] = _in_subprocess(speech, transcript, threads, env)
    if long_minutes > 0:
        audio = decode_audio(speech)
        reps = int(np.ceil(long_minutes * 60 / audio.duration))
        long = np.tile(audio.samples, reps)[: int(long_minutes * 60 * audio.sample_rate)]
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "long.wav"
            _write_wav(path, long, audio.sample_rate)
            report["long"] = _in_subprocess(path, None, threads, env)
        base_rtf = report["recognised"]["real_time_factor"]
        report["long"]["rtf_vs_short"] = round(report["long"]["real_time_factor"] / base_rtf, 2)
    return report


def _cpus() -> str:
    models = [line.split(":", 1)[1].strip() for line in _cpuinfo().splitlines() if line.startswith("model name")]
    return f"{os.cpu_count()} x {models[0]}" if models else f"{os.cpu_count()} CPUs"


def _cpuinfo() -> str:
    try:
        return Path("/proc/cpuinfo").read_text()
    except OSError:
        return ""


def format_bench(report: dict[str, Any]) -> str:
    lines = [f"speech: {report['speech']}  ({report['cpus']}, {report['threads']} threads, {report['asr']})"]
    for case in ("recognised", "streamed", "transcript_given", "long"):
        r = report.get(case)
        if not r:
            continue
        stages = ", ".join(f"{k} {v:.2f}" for k, v in r["stages_s"].items())
        lines.append(f"{case:>16}: {r['audio_s']:7.1f} s audio in {r['total_s']:6.2f} s (RTF {r['real_time_factor']:.3f}); "
                     f"peak {r['peak_rss_mb']:.0f} MB + workers {r['peak_worker_rss_mb']:.0f} MB; "
                     f"{r['words']} words, {r['placements']} gestures")
        if case == "streamed":
            lines[-1] += f"; first piece after {r['stages_s'].get('first_piece', float('nan')):.2f} s"
        if len(r.get("runs_s", [])) > 1:
            lines[-1] += f"\n{'':>18}median of {len(r['runs_s'])} runs: " + ", ".join(f"{t:.2f}" for t in r["runs_s"])
        lines.append(f"{'':>18}stages (s): {stages}")
        if case == "streamed" and "cold_cli" in report:
            cold = report["cold_cli"]
            lines.append(f"{'cold CLI':>16}: `gesticulate synth` in a fresh process {cold['total_s']:6.2f} s "
                         f"= {cold['vs_warm']:.2f} x the warm time")
            if len(cold.get("runs_s", [])) > 1:
                lines[-1] += " (medians; runs " + ", ".join(f"{t:.2f}" for t in cold["runs_s"]) + ")"
    return "\n".join(lines)


if __name__ == "__main__":
    # Child process of run_bench: speech path, threads, batch|streamed; transcript on stdin (empty: recognise).
    text = sys.stdin.read().strip()
    print(json.dumps(run_case(Path(sys.argv[1]), text or None, int(sys.argv[2]), sys.argv[3] == "streamed")))
