"""The live sessions' process: the engine (pipeline/live.py) beside the server, and the server's handle on it.

Why a process: drawing and recognising four sessions keeps both cores busy, and much of it is
Python holding the GIL (features, conditions, JSON); in the server's process that would stall
the event loop, and /api/health must answer in under 100 ms. One process serves every session,
so the models are loaded once (~1 GB) and its drawing thread can order the sessions' windows by
deadline. It runs at a lower priority than the server (nice 5) and above the batch workers (10).

The pipe carries binary records both ways: ``<IBI`` (payload bytes, kind, session number), then the
payload. To the process: OPEN (JSON: style, seed, save, folder), AUDIO (s16le samples), STOP (the
person stopped), DROP (the connection is gone: finish and save without messages). From it: READY
once (JSON), FRAMES (``<II`` first frame and count, then the message's JSON text), TEXT (a message's
JSON text, passed on as it is), END (JSON: the take's fields), FAILED (JSON: why the models did not load).
The server never parses what it passes on, except to trim frames past their deadline.
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import gc
import json
import logging
import math
import os
import queue
import struct
import subprocess
import sys
import threading
import time
import wave
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO, Any

import numpy as np

from gesticulate.constants import FPS
from gesticulate.formats.bvh import format_bvh
from gesticulate.formats.motion_json import motion_to_json
from gesticulate.motion.motion import Motion
from gesticulate.pipeline import Synthesizer
from gesticulate.pipeline.live import RATE, LiveConfig, LiveEngine, LiveRequest, LiveSession, message_text
from gesticulate.server.models import ModelLoadError, load_synthesizer, warm_up
from gesticulate.server.store import AUDIO_FILE, write_take_files
from gesticulate.server.synth_process import _die_with_parent
from gesticulate.skeleton import canonical_skeleton
from gesticulate.transcript.asr_model import AsrModelError
from gesticulate.transcript.engines import AsrConfig, load_recognizer
from gesticulate.transcript.recognizer import Recognizer

log = logging.getLogger("gesticulate.server")
HEADER = struct.Struct("<IBI")
FRAMES_HEAD = struct.Struct("<II")
OPEN, AUDIO, STOP, DROP = 1, 2, 3, 4
READY, FRAMES, TEXT, END, FAILED = 10, 11, 12, 13, 14
NICENESS = 5
ASR_NICENESS = 5  # the recogniser's compute thread, below the live process's drawing
AUDIO_PART = "live-audio.wav.tmp"  # the store's recovery removes a take's *.tmp files
MOTION_PART = "live-motion.f32.tmp"
CRASHED = "live mode stopped unexpectedly on the server: this session could not be saved"
BUSY = "the server cannot take more live audio now: try again in a moment"
START_TIMEOUT_S = 120.0  # the first session waits this long at most for the models to load


def write_record(out: IO[bytes], kind: int, session: int, payload: bytes) -> None:
    out.write(HEADER.pack(len(payload), kind, session) + payload)
    out.flush()


def read_record(src: IO[bytes]) -> tuple[int, int, bytes] | None:
    """One record, or None at the end of the pipe."""
    head = _read_exactly(src, HEADER.size)
    if head is None:
        return None
    size, kind, session = HEADER.unpack(head)
    payload = _read_exactly(src, size) if size else b""
    return None if payload is None else (kind, session, payload)


def _read_exactly(src: IO[bytes], n: int) -> bytes | None:
    parts, got = [], 0
    while got < n:
        part = src.read(n - got)
        if not part:
            return None
        parts.append(part)
        got += len(part)
    return b"".join(parts)


# --- a live take on disk ----------------------------------------------------------------------------------------------

class TakeWriter:
    """A live take's audio and motion, written into its folder as they come (memory stays flat)."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.joints = canonical_skeleton().num_joints
        self._wav = wave.open(str(folder / AUDIO_PART), "wb")  # noqa: SIM115 (open for the session; finish closes it)
        self._wav.setnchannels(1)
        self._wav.setsampwidth(2)
        self._wav.setframerate(RATE)
        self._motion = (folder / MOTION_PART).open("wb")

    def audio(self, pcm: bytes) -> None:
        self._wav.writeframesraw(pcm)

    def motion(self, piece: Motion) -> None:
        rows = np.concatenate([piece.root_positions, piece.rotations.reshape(piece.num_frames, -1)], axis=1)
        self._motion.write(rows.astype("<f4").tobytes())

    def finish(self, doc: dict[str, Any]) -> Motion:
        """The take's files in place: audio.wav, motion.json, take.bvh (each complete before it is moved there)."""
        self._wav.close()  # writes the header's lengths
        self._motion.close()
        rows = np.fromfile(self.folder / MOTION_PART, dtype="<f4").astype(np.float64).reshape(-1, 3 + 4 * self.joints)
        motion = Motion(canonical_skeleton(), FPS, rows[:, :3], rows[:, 3:].reshape(len(rows), self.joints, 4), doc["meta"])
        body = motion_to_json(motion, words=doc["words"], segments=doc["segments"], gamma=doc["gamma"])
        write_take_files(self.folder, body, format_bvh(motion))
        with (self.folder / AUDIO_PART).open("rb+") as f:
            os.fsync(f.fileno())
        os.replace(self.folder / AUDIO_PART, self.folder / AUDIO_FILE)
        (self.folder / MOTION_PART).unlink(missing_ok=True)
        return motion

    def discard(self) -> None:
        self._wav.close()
        self._motion.close()
        for name in (AUDIO_PART, MOTION_PART):
            (self.folder / name).unlink(missing_ok=True)


def save_take(session: LiveSession) -> dict[str, Any]:
    """A finished session's take written (when it was to be saved and heard anything): the END message's fields."""
    timings = {k: round(float(v), 4) for k, v in session.timings.items()}
    fields: dict[str, Any] = {"saved": False, "duration": round(session.samples / RATE, 3), "timings": timings}
    writer = session.writer
    if not isinstance(writer, TakeWriter):
        return fields
    if session.samples == 0:
        writer.discard()
        return fields
    try:
        motion = writer.finish(session.take_document())
    except OSError as err:  # the take was deleted meanwhile, or the disk is full
        log.warning("live take not saved: %s", err)
        writer.discard()
        return {**fields, "error": "the take could not be saved"}
    return {**fields, "saved": True, "frames": motion.num_frames, "fps": motion.fps, "gamma": session.gamma,
            "inverted_prompt": session.inverted_prompt, "style": session.request.style, "words": len(session.words),
            "segments": len(session.placements)}


# --- inside the live process ------------------------------------------------------------------------------------------

def _load(models_dir: Path, threads: int) -> Synthesizer:
    """The models; the recogniser at a lower priority: it runs beside the drawing, which has
    deadlines, and gets what the drawing leaves of the CPU. Greedy decoding: a word sooner is worth more here than
    the beam's better words (docs/ASR.md; the saved take keeps what was recognised live)."""
    base = AsrConfig.from_env(threads=1)
    asr = replace(base, whisper=replace(base.whisper, beam_size=1))
    try:
        synth = Synthesizer.load(models_dir, threads=threads, asr=asr)
    except AsrModelError as err:
        raise ModelLoadError(str(err)) from None
    except Exception:
        return load_synthesizer(models_dir, threads)  # raises ModelLoadError naming the file at fault
    quiet = replace(synth, recognizer=_lower_priority(lambda: load_recognizer(asr)))
    del synth
    gc.collect()
    with contextlib.suppress(OSError, AttributeError):  # not glibc: the first recogniser's memory stays reserved
        ctypes.CDLL("libc.so.6").malloc_trim(0)  # give the first recogniser's ~150 MB back (measured in the soak)
    return quiet


def _lower_priority(make: Callable[[], Recognizer]) -> Recognizer:
    """``make()`` run in a thread ``ASR_NICENESS`` below this one: CTranslate2 computes in a worker thread that the
    loading thread starts (measured), and a Linux thread inherits its creator's nice value. Only that thread: the
    recognition thread itself takes the GIL, and a starved holder would stall the drawing."""
    out: list[Recognizer] = []

    def load() -> None:
        tid = threading.get_native_id()
        os.setpriority(os.PRIO_PROCESS, tid, os.getpriority(os.PRIO_PROCESS, tid) + ASR_NICENESS)
        out.append(make())

    thread = threading.Thread(target=load, name="live-asr-load")
    thread.start()
    thread.join()
    if not out:
        raise ModelLoadError("the recogniser did not load (its message is above)")
    return out[0]

def main(argv: list[str]) -> int:
    models_dir, threads, parent = Path(argv[0]), int(argv[1]), int(argv[2])
    config = LiveConfig(**json.loads(argv[3]))
    _die_with_parent(parent)
    os.nice(NICENESS)
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # a library's stray print goes to the log, not into the records
    lock = threading.Lock()

    def send(kind: int, session: int, payload: bytes) -> None:
        with lock:
            write_record(out, kind, session, payload)

    try:
        synth = _load(models_dir, threads)
        warm_up(synth, models_dir)
    except ModelLoadError as err:
        send(FAILED, 0, json.dumps({"message": str(err)}).encode())
        return 2

    def emit(sid: str, kind: str, body: dict[str, Any]) -> None:
        n = int(sid)
        if kind == "frames":
            text = message_text("frames", body).encode()
            send(FRAMES, n, FRAMES_HEAD.pack(body["start"], len(body["frames"])) + text)
        elif kind == "end":
            send(END, n, json.dumps(body).encode())
        else:
            send(TEXT, n, message_text(kind, body).encode())

    engine = LiveEngine(synth, config, emit, save_take)
    send(READY, 0, json.dumps({"joints": list(canonical_skeleton().names)}).encode())
    stdin = sys.stdin.buffer
    while (record := read_record(stdin)) is not None:
        kind, n, payload = record
        sid = str(n)
        if kind == OPEN:
            spec = json.loads(payload)
            folder = Path(spec["folder"]) if spec.get("folder") else None
            try:
                sink = TakeWriter(folder) if folder is not None else None
            except OSError as err:
                log.warning("live take folder not writable: %s", err)
                sink = None
            engine.open(sid, LiveRequest(spec.get("style", ""), int(spec.get("seed", 0)), sink is not None), sink)
        elif kind == AUDIO:
            engine.feed(sid, payload)
        elif kind in (STOP, DROP):
            engine.stop(sid, listening=kind == STOP)
    engine.close()
    return 0


# --- the server's handle ----------------------------------------------------------------------------------------------

Deliver = Callable[[int, int, bytes], None]  # kind, session, payload: called from the reader thread


class LiveProcess:
    """Starts the live process, writes to it from one thread (never the event loop) and reads from another."""

    def __init__(self, models_dir: Path, threads: int, config: LiveConfig, deliver: Deliver) -> None:
        config_json = json.dumps({"delay_s": config.delay_s, "steps": config.steps, "max_seconds": config.max_seconds})
        self._command = [sys.executable, "-m", "gesticulate.server.live_process", str(models_dir), str(threads),
                         str(os.getpid()), config_json]
        self._deliver = deliver
        self._proc: subprocess.Popen[bytes] | None = None
        self._outbox: queue.Queue[bytes | None] = queue.Queue(maxsize=4096)
        self.ready = threading.Event()
        self.joints: list[str] = []
        self.error: str | None = None
        self._threads: list[threading.Thread] = []

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid

    @property
    def alive(self) -> bool:
        return self._proc is not None and self._proc.poll() is None

    def start(self) -> None:
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
        self._proc = subprocess.Popen(self._command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
        self._threads = [threading.Thread(target=self._read, name="live-read", daemon=True),
                         threading.Thread(target=self._write, name="live-write", daemon=True)]
        for t in self._threads:
            t.start()

    def send(self, kind: int, session: int, payload: bytes = b"") -> bool:
        """Queue a record for the process; False when it cannot take more (stuck or gone)."""
        try:
            self._outbox.put_nowait(HEADER.pack(len(payload), kind, session) + payload)
            return True
        except queue.Full:
            return False

    def stop(self, timeout: float = 5.0) -> None:
        if self._proc is None:
            return
        self._outbox.put(None)
        try:
            self._proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        for t in self._threads:
            t.join(timeout)

    def _write(self) -> None:
        assert self._proc is not None and self._proc.stdin is not None
        stdin = self._proc.stdin
        while (data := self._outbox.get()) is not None:
            try:
                stdin.write(data)
                stdin.flush()
            except OSError:
                break
        with contextlib.suppress(OSError):
            stdin.close()

    def _read(self) -> None:
        assert self._proc is not None and self._proc.stdout is not None
        src = self._proc.stdout
        while (record := read_record(src)) is not None:
            kind, session, payload = record
            if kind == READY:
                self.joints = json.loads(payload)["joints"]
                self.ready.set()
            elif kind == FAILED:
                self.error = json.loads(payload)["message"]
                self.ready.set()
            else:
                self._deliver(kind, session, payload)
        if not self.ready.is_set():
            self.error = self.error or "the live process exited while loading the models (its messages are above)"
            self.ready.set()
        self._deliver(FAILED, 0, b"")  # every session still open ends


@dataclass
class Slot:
    """One admitted session as the server sees it: what the process sent it, waiting for its connection's sender."""

    number: int
    loop: asyncio.AbstractEventLoop
    delay_s: float
    admitted: float = field(default_factory=time.monotonic)
    audio_t0: float | None = None  # when its first audio arrived: the clock of its frames' deadlines
    inbox: deque[tuple[int, bytes]] = field(default_factory=deque)
    wake: asyncio.Event = field(default_factory=asyncio.Event)
    dropped_frames: int = 0
    # Called (in a thread of its own) with the END fields when the process has finished the session, whether or not
    # its connection is still there: the take's record. Returns whether there is a take.
    finish: Callable[[dict[str, Any]], bool] | None = None

    def deadline(self, frame: int) -> float:
        """When frame ``frame`` is due on the page (inf before any audio)."""
        return math.inf if self.audio_t0 is None else self.audio_t0 + frame / FPS + self.delay_s

    def push(self, kind: int, payload: bytes) -> None:
        """(On the event loop.) Queue a record; frames already past their deadline leave the queue, so a client that
        reads slowly or not at all never makes it grow."""
        now = time.monotonic()
        kept: deque[tuple[int, bytes]] = deque()
        for k, p in self.inbox:
            if k == FRAMES and self.deadline(sum(FRAMES_HEAD.unpack_from(p)) - 1) < now:
                self.dropped_frames += FRAMES_HEAD.unpack_from(p)[1]
            else:
                kept.append((k, p))
        kept.append((kind, payload))
        self.inbox = kept
        self.wake.set()


class LiveHost:
    """The server's live sessions: admission (at most ``max_sessions``), the process (started at the first session,
    restarted after a crash), and the records between it and each session's connection."""

    def __init__(self, models_dir: Path, threads: int, config: LiveConfig, max_sessions: int) -> None:
        self.models_dir, self.threads, self.config, self.max_sessions = models_dir, threads, config, max_sessions
        self._lock = threading.Lock()
        self._slots: dict[int, Slot] = {}
        self._next = 1
        self._process: LiveProcess | None = None
        self._recent_s: deque[float] = deque(maxlen=16)
        self._closed = False

    @property
    def count(self) -> int:
        with self._lock:
            return len(self._slots)

    @property
    def pid(self) -> int | None:
        with self._lock:
            return None if self._process is None else self._process.pid

    def admit(self) -> Slot | None:
        """A place for a new session, or None when ``max_sessions`` are live."""
        with self._lock:
            if self._closed or len(self._slots) >= self.max_sessions:
                return None
            slot = Slot(self._next, asyncio.get_running_loop(), self.config.delay_s)
            self._next = self._next % 0xFFFFFFFF + 1
            self._slots[slot.number] = slot
            return slot

    def retry_after(self) -> int:
        """Seconds until a place is likely free: a recent session's length less how long the oldest has run."""
        with self._lock:
            typical = sorted(self._recent_s)[len(self._recent_s) // 2] if self._recent_s else 30.0
            oldest = min((s.admitted for s in self._slots.values()), default=time.monotonic())
        left = min(typical - (time.monotonic() - oldest), self.config.max_seconds)
        return max(1, math.ceil(left))

    def release(self, slot: Slot) -> None:
        with self._lock:
            if self._slots.pop(slot.number, None) is not None:
                self._recent_s.append(time.monotonic() - slot.admitted)

    def start(self) -> None:
        """Start the process now (else the first session starts it and waits for the models)."""
        self._process_now()

    def _process_now(self) -> LiveProcess:
        with self._lock:
            if self._process is None or not self._process.alive:
                if self._process is not None:
                    self._process.stop(0.0)
                self._process = LiveProcess(self.models_dir, self.threads, self.config, self._deliver)
                self._process.start()
            return self._process

    async def open(self, slot: Slot, spec: dict[str, Any]) -> str | None:
        """Open the session in the process (waiting for its models the first time); an error message, or None."""
        proc = self._process_now()
        await asyncio.to_thread(proc.ready.wait, START_TIMEOUT_S)
        if not proc.ready.is_set() or proc.error:
            log.error("live process not ready: %s", proc.error)
            return "live mode is not available on this server now (see the server log)"
        return None if proc.send(OPEN, slot.number, json.dumps(spec).encode()) else BUSY

    @property
    def joints(self) -> list[str]:
        with self._lock:
            return [] if self._process is None else self._process.joints

    def send(self, slot: Slot, kind: int, payload: bytes = b"") -> bool:
        with self._lock:
            proc = self._process
        return proc is not None and proc.send(kind, slot.number, payload)

    def close(self) -> None:
        with self._lock:
            self._closed = True
            proc, self._process = self._process, None
        if proc is not None:
            proc.stop()

    def _deliver(self, kind: int, session: int, payload: bytes) -> None:
        """(The reader thread.) Hand a record to its session's event loop; a session's END (and FAILED, the process
        gone, for every session) first finishes its take and frees its place, whether its connection is there or not."""
        with self._lock:
            slots = list(self._slots.values()) if kind == FAILED and session == 0 else \
                [s for s in (self._slots.get(session),) if s is not None]
        for slot in slots:
            if kind in (END, FAILED):
                fields = json.loads(payload) if kind == END else {"saved": False, "error": CRASHED}
                threading.Thread(target=self._end, args=(slot, fields), name="live-end", daemon=True).start()
            else:
                self._to_loop(slot, kind, payload)

    def _end(self, slot: Slot, fields: dict[str, Any]) -> None:
        try:
            taken = slot.finish(fields) if slot.finish is not None else False
        except Exception:
            log.exception("live take record not finished")
            taken = False
        self.release(slot)
        self._to_loop(slot, END, json.dumps({**fields, "taken": taken}).encode())

    @staticmethod
    def _to_loop(slot: Slot, kind: int, payload: bytes) -> None:
        with contextlib.suppress(RuntimeError):  # its loop is closed: the connection is long gone
            slot.loop.call_soon_threadsafe(slot.push, kind, payload)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
