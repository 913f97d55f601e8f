"""A synthesis worker process: loads the models once, then makes the takes sent to it, one at a time.

Why a process and not a thread of the server: pocketsphinx keeps the GIL while it decodes an
utterance (seconds), which with thread workers stalled the event loop and gave /api/health answers
of 4-6 s. A process also keeps a native crash inside one take from taking the server with it.

Protocol, JSON lines both ways. The server writes one job per line to the process's stdin. The
process answers on its original stdout (fd 1 is then pointed at stderr, so a library's stray print
cannot break the stream): first `{"type": "ready"}` or `{"type": "error", "message": ...}`; then per
job any number of `{"type": "progress", "stage", "fraction"}` and `{"type": "piece", "piece"}` (the
take's motion, made in streamed pieces: `pipeline/stream.py`) and one `{"type": "done", "fields"}`
or `{"type": "failed", "error"}`. It writes the take's motion JSON and BVH itself (atomically, into
the take's folder), so only small messages and the pieces of motion cross the pipe.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import logging
import os
import signal
import subprocess
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from gesticulate.audio.decode import AudioDecodeError, DecodedAudio
from gesticulate.pipeline import SynthesisError, Synthesizer
from gesticulate.pipeline.stream import synthesize_streamed
from gesticulate.server.jobs import TakeJob
from gesticulate.server.models import ModelLoadError, load_synthesizer, warm_up
from gesticulate.server.store import AUDIO_FILE, read_wav, write_take_files

log = logging.getLogger("gesticulate.server")
INTERNAL_ERROR = "the take could not be made (an internal error; see the server log)"
CRASHED = "the synthesis process stopped unexpectedly; the take was not made"
NICENESS = 10


class SynthProcess:
    """The server's handle on one worker process (used from one thread at a time)."""

    def __init__(self, models_dir: Path, threads: int) -> None:
        self._command = [sys.executable, "-m", "gesticulate.server.synth_process", str(models_dir), str(threads),
                         str(os.getpid())]
        self._proc: subprocess.Popen[str] | None = None
        self._stopped = False

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid

    def start(self) -> None:
        # The child imports what this process imports, from the same places (a checkout run without installing).
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
        self._proc = subprocess.Popen(self._command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1,
                                      env=env)

    def wait_ready(self) -> None:
        message = self._read()
        if message is None:
            raise ModelLoadError("the synthesis process exited while loading the models (its messages are above)")
        if message["type"] == "error":
            raise ModelLoadError(message["message"])

    def run(self, job: TakeJob, progress: Callable[[str, float], None],
            piece: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
        """Make one take; returns its `done` or `failed` message (a crashed process is restarted).

        `piece` gets each finished stretch of motion as it is made (`pipeline.stream.Piece.document`).
        """
        if self._proc is None or self._proc.poll() is not None:
            self._restart()
        assert self._proc is not None and self._proc.stdin is not None
        try:
            self._proc.stdin.write(json.dumps(job.to_message()) + "\n")
            self._proc.stdin.flush()
        except OSError:
            self._restart()
            return {"type": "failed", "error": CRASHED}
        while (message := self._read()) is not None:
            if message["type"] == "piece":
                if piece is not None:
                    piece(message["piece"])
            elif message["type"] != "progress":
                return message
            else:
                progress(message["stage"], float(message["fraction"]))
        if not self._stopped:
            log.error("synthesis process %s stopped (status %s) during take %s", self.pid, self._proc.wait(), job.take_id)
            self._restart()
        return {"type": "failed", "error": CRASHED}

    def stop(self, timeout: float) -> None:
        """Ask it to exit (end of its stdin), then kill it if it is still busy after `timeout`."""
        self._stopped = True
        if self._proc is None:
            return
        if self._proc.stdin is not None:
            self._proc.stdin.close()
        try:
            self._proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()

    def _restart(self) -> None:
        if self._stopped:
            return
        if self._proc is not None and self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
        self.start()
        try:
            self.wait_ready()
        except ModelLoadError as err:
            log.error("synthesis process could not restart: %s", err)

    def _read(self) -> dict[str, Any] | None:
        assert self._proc is not None and self._proc.stdout is not None
        line = self._proc.stdout.readline()
        return json.loads(line) if line else None


def start_all(models_dir: Path, threads: int, count: int) -> list[SynthProcess]:
    """Start `count` worker processes side by side and wait until all have loaded the models."""
    procs = [SynthProcess(models_dir, threads) for _ in range(count)]
    for p in procs:
        p.start()
    try:
        for p in procs:
            p.wait_ready()
    except BaseException:
        for p in procs:
            p.stop(0.0)
        raise
    return procs


# --- inside the worker process -----------------------------------------------------------------------------------------

def _die_with_parent(parent: int) -> None:
    """Be killed with the server, even by SIGKILL (Linux), so no orphan finishes a take after a restart."""
    with contextlib.suppress(OSError, AttributeError):  # not Linux: the process ends when its stdin closes instead
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:
        os._exit(0)  # the server died before the line above


def saved_audio(folder: Path, max_seconds: float) -> DecodedAudio:
    """The take's speech as the server saved it after decoding the upload (no second decode)."""
    samples, rate = read_wav(folder / AUDIO_FILE)
    if len(samples) > max_seconds * rate:
        raise AudioDecodeError(f"the audio is longer than {max_seconds:g} s")
    return DecodedAudio(samples, rate, "wav", "pcm_s16le", rate, 1)


def make_take(synth: Synthesizer, job: TakeJob, send: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    try:
        audio = saved_audio(job.folder, job.max_seconds)
        result = synthesize_streamed(synth, audio, job.request, lambda p: send({"type": "piece", "piece": p.document()}),
                                     lambda s, f: send({"type": "progress", "stage": s, "fraction": f}), job.timings)
        send({"type": "progress", "stage": "save", "fraction": 0.0})
        t0 = time.perf_counter()
        doc = result.document()
        doc["meta"] = {**doc.get("meta", {}), "take": job.take_id}
        write_take_files(job.folder, doc, result.bvh())
        timings = {**result.timings, "save": round(time.perf_counter() - t0, 4)}
        fields = {"frames": result.motion.num_frames, "fps": result.motion.fps, "gamma": result.gamma,
                  "inverted_prompt": result.inverted_prompt, "style": result.request.style, "words": len(result.words),
                  "segments": len(result.placements), "timings": timings}
        return {"type": "done", "fields": fields}
    except (SynthesisError, AudioDecodeError) as err:  # their messages are meant for the user
        return {"type": "failed", "error": str(err)}
    except Exception:
        traceback.print_exc()
        return {"type": "failed", "error": INTERNAL_ERROR}


def main(argv: list[str]) -> int:
    models_dir, threads, parent = Path(argv[0]), int(argv[1]), int(argv[2])
    _die_with_parent(parent)
    # Below the server in CPU priority: with every core making takes, the event loop still gets a core at once.
    os.nice(NICENESS)
    channel: IO[str] = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)

    def send(message: dict[str, Any]) -> None:
        channel.write(json.dumps(message) + "\n")
        channel.flush()

    try:
        synth = load_synthesizer(models_dir, threads)
        warm_up(synth, models_dir)
    except ModelLoadError as err:
        send({"type": "error", "message": str(err)})
        return 2
    send({"type": "ready"})
    for line in sys.stdin:
        send(make_take(synth, TakeJob.from_message(json.loads(line)), send))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
