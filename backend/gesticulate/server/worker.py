"""The bounded pool that makes takes, off the event loop.

One thread per worker process (`synth_process`, each with its own Synthesizer): the thread sends a
job and waits on the pipe, so it holds no GIL while the take is made and the event loop keeps
answering. Admission is bounded: at most ``workers + queue_size`` takes in flight; beyond that the
caller answers 503.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from gesticulate.pipeline import STAGES, SynthesisRequest
from gesticulate.pipeline.synthesize import overall_fraction as synthesis_fraction
from gesticulate.server.jobs import TakeJob
from gesticulate.server.store import TakeStore, utc_now
from gesticulate.server.synth_process import SynthProcess

TAKE_STAGES = (*STAGES, "save")
# Saving is quick; it gets a sliver of the bar so that 100 % means the files are in place.
_SAVE_SHARE = 0.02


def overall_fraction(stage: str, stage_fraction: float) -> float:
    """The whole take's fraction done when `stage` is `stage_fraction` done."""
    if stage == "save":
        return 1.0 - _SAVE_SHARE + _SAVE_SHARE * stage_fraction
    return synthesis_fraction(stage, stage_fraction) * (1.0 - _SAVE_SHARE)


@dataclass
class Progress:
    status: str
    stage: str
    stage_fraction: float = 0.0
    fraction: float = 0.0

    def event(self) -> dict[str, Any]:
        return {"status": self.status, "stage": self.stage, "fraction": round(self.fraction, 4),
                "stage_fraction": round(self.stage_fraction, 4)}


@dataclass
class TakePool:
    store: TakeStore
    processes: list[SynthProcess]
    queue_size: int
    max_seconds: float
    _lock: threading.Condition = field(default_factory=threading.Condition)
    _queue: deque[TakeJob] = field(default_factory=deque)
    _live: dict[str, Progress] = field(default_factory=dict)  # every take admitted and not yet finished
    _pieces: dict[str, list[str]] = field(default_factory=dict)  # the running takes' motion so far, as JSON
    _running: int = 0
    _recent_s: deque[float] = field(default_factory=lambda: deque(maxlen=16))
    _threads: list[threading.Thread] = field(default_factory=list)
    _stopping: bool = False

    @property
    def capacity(self) -> int:
        return len(self.processes) + self.queue_size

    def state(self) -> dict[str, int]:
        with self._lock:
            return {"running": self._running, "queued": len(self._live) - self._running, "capacity": self.capacity}

    def progress(self, take_id: str) -> Progress | None:
        with self._lock:
            p = self._live.get(take_id)
            return None if p is None else Progress(p.status, p.stage, p.stage_fraction, p.fraction)

    def pieces(self, take_id: str, start: int = 0) -> list[str]:
        """The JSON of the running take's finished pieces from the ``start``-th on (none once it is finished)."""
        with self._lock:
            return self._pieces.get(take_id, [])[start:]

    def retry_after(self) -> int:
        """Seconds until a slot is likely free: a recent take's run time over the workers."""
        with self._lock:
            typical = sorted(self._recent_s)[len(self._recent_s) // 2] if self._recent_s else 10.0
        return max(1, math.ceil(typical / len(self.processes)))

    def reserve(self, take_id: str) -> bool:
        """Hold a place for a take about to be saved; False when the pool is full."""
        with self._lock:
            if self._stopping or len(self._live) >= self.capacity:
                return False
            self._live[take_id] = Progress("queued", "decode", 1.0, overall_fraction("decode", 1.0))
            return True

    def is_full(self) -> bool:
        with self._lock:
            return len(self._live) >= self.capacity

    def release(self, take_id: str) -> None:
        """Give back a reservation whose take was never saved."""
        with self._lock:
            self._live.pop(take_id, None)

    def submit(self, take_id: str, request: SynthesisRequest, timings: dict[str, float]) -> None:
        with self._lock:
            job = TakeJob(take_id, self.store.folder(take_id), request, timings, self.max_seconds + 1.0)
            self._queue.append(job)
            self._lock.notify()

    def cancel_queued(self, take_id: str) -> bool:
        """Drop a take that waits (not yet running); False if it is not waiting."""
        with self._lock:
            for job in self._queue:
                if job.take_id == take_id:
                    self._queue.remove(job)
                    del self._live[take_id]
                    return True
            return False

    def start(self) -> None:
        if self._stopping:
            raise RuntimeError("a stopped pool cannot start again")
        for i, proc in enumerate(self.processes):
            t = threading.Thread(target=self._work, args=(proc,), name=f"take-worker-{i}", daemon=True)
            t.start()
            self._threads.append(t)

    def stop(self, timeout: float = 5.0) -> None:
        """Stop taking jobs; a take still running past `timeout` is left `running`, so the next start-up fails it."""
        with self._lock:
            self._stopping = True
            self._lock.notify_all()
        deadline = time.monotonic() + timeout
        for proc in self.processes:
            proc.stop(max(0.0, deadline - time.monotonic()))
        for t in self._threads:
            t.join(max(0.0, deadline - time.monotonic()))

    def _next(self) -> TakeJob | None:
        with self._lock:
            while not self._queue and not self._stopping:
                self._lock.wait()
            if self._stopping:
                return None
            job = self._queue.popleft()
            self._running += 1
            self._live[job.take_id] = Progress("running", "transcribe")
            return job

    def _work(self, proc: SynthProcess) -> None:
        while (job := self._next()) is not None:
            t0 = time.perf_counter()
            try:
                self._make(proc, job)
            finally:
                with self._lock:
                    self._running -= 1
                    self._live.pop(job.take_id, None)
                    self._pieces.pop(job.take_id, None)
                    self._recent_s.append(time.perf_counter() - t0)

    def _report(self, take_id: str, stage: str, fraction: float) -> None:
        with self._lock:
            p = self._live.get(take_id)
            if p is not None:
                p.stage, p.stage_fraction, p.fraction = stage, fraction, overall_fraction(stage, fraction)

    def _add_piece(self, take_id: str, piece: dict[str, Any]) -> None:
        text = json.dumps(piece, separators=(",", ":"))
        with self._lock:
            if take_id in self._live:
                self._pieces.setdefault(take_id, []).append(text)

    def _make(self, proc: SynthProcess, job: TakeJob) -> None:
        take_id = job.take_id
        if self.store.update(take_id, status="running", stage="transcribe") is None:
            return
        message = proc.run(job, lambda stage, fraction: self._report(take_id, stage, fraction),
                           lambda piece: self._add_piece(take_id, piece))
        with self._lock:
            if self._stopping:
                return  # shut down mid-take: left `running`, failed with a message at the next start-up
        if message["type"] == "done":
            self.store.update(take_id, status="done", finished=utc_now(), stage="save", progress=1.0, error=None,
                              **message["fields"])
        else:
            self.store.update(take_id, status="failed", error=message["error"], finished=utc_now())
