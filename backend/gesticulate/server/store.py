"""Takes on disk: one SQLite database (WAL) for the records, one folder of files per take.

A take's files are written to a temporary name and moved into place (os.replace), and its record
says `done` only after all of them are there, so a crash never leaves a take that looks finished
but is half-written. File names come from the take id only, never from anything a user sent.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import sqlite3
import string
import threading
import wave
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

TAKE_ID = re.compile(r"^t_[0-9a-z_]{6,40}$")
INTERRUPTED = "the server stopped while this take was being made"
AUDIO_FILE, MOTION_FILE, BVH_FILE = "audio.wav", "motion.json", "take.bvh"
_TMP_SUFFIX = ".tmp"
_ID_ALPHABET = string.digits + string.ascii_lowercase

_SCHEMA = """
CREATE TABLE IF NOT EXISTS takes (
    id TEXT PRIMARY KEY,
    created TEXT NOT NULL,
    status TEXT NOT NULL,
    doc TEXT NOT NULL
)
"""


def new_take_id(now: datetime | None = None) -> str:
    now = now or datetime.now(UTC)
    return f"t_{now:%Y%m%d_%H%M%S}_{''.join(secrets.choice(_ID_ALPHABET) for _ in range(6))}"


def utc_now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def valid_take_id(take_id: str) -> bool:
    return TAKE_ID.fullmatch(take_id) is not None


def write_atomic(path: Path, write: Callable[[Path], object]) -> None:
    """Let `write` fill a temporary file beside `path`, flush it to disk, then move it into place."""
    tmp = path.with_name(path.name + _TMP_SUFFIX)
    try:
        write(tmp)
        with tmp.open("rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_wav(path: Path, samples: np.ndarray, sample_rate: int) -> None:
    """Float samples in [-1, 1] as a mono 16-bit PCM WAV."""
    pcm = (np.clip(samples, -1.0, 1.0) * 32767.0).round().astype("<i2")

    def write(tmp: Path) -> None:
        with wave.open(str(tmp), "wb") as w:
            w.setnchannels(1)
            w.setsampwidth(2)
            w.setframerate(sample_rate)
            w.writeframes(pcm.tobytes())

    write_atomic(path, write)


def write_take_files(folder: Path, motion_doc: dict[str, Any], bvh_text: str) -> None:
    """A made take's motion JSON and BVH, each moved into place only once complete."""
    write_atomic(folder / MOTION_FILE, lambda p: p.write_text(json.dumps(motion_doc, separators=(",", ":"))))
    write_atomic(folder / BVH_FILE, lambda p: p.write_text(bvh_text))


def read_wav(path: Path) -> tuple[np.ndarray, int]:
    """The samples (float32 in [-1, 1]) and rate of a WAV this module wrote: the saved, already decoded upload."""
    with wave.open(str(path), "rb") as w:
        if w.getnchannels() != 1 or w.getsampwidth() != 2:
            raise ValueError(f"{path} is not the store's mono 16-bit WAV")
        pcm = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2")
        return (pcm.astype(np.float32) / 32767.0), w.getframerate()


class TakeStore:
    """The records and files of every take under ``home``; safe to use from several threads."""

    def __init__(self, home: Path) -> None:
        self.home = home
        self.takes_dir = home / "takes"
        self.takes_dir.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()
        self._db = sqlite3.connect(home / "takes.sqlite3", check_same_thread=False, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute(_SCHEMA)

    def close(self) -> None:
        with self._lock:
            self._db.close()

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield self._db
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    def folder(self, take_id: str) -> Path:
        if not valid_take_id(take_id):
            raise ValueError(f"not a take id: {take_id!r}")
        return self.takes_dir / take_id

    def file(self, take_id: str, name: str) -> Path:
        return self.folder(take_id) / name

    def recover(self) -> int:
        """After a restart: fail the takes that were queued or running, drop stray files. Returns how many failed."""
        with self._transaction() as db:
            rows = db.execute("SELECT id, doc FROM takes WHERE status IN ('queued', 'running')").fetchall()
            for take_id, doc_text in rows:
                doc = json.loads(doc_text)
                doc.update(status="failed", error=INTERRUPTED, finished=utc_now())
                db.execute("UPDATE takes SET status = ?, doc = ? WHERE id = ?", ("failed", json.dumps(doc), take_id))
            known = {r[0] for r in db.execute("SELECT id FROM takes")}
        for entry in self.takes_dir.iterdir():
            if entry.name not in known:
                # A take deleted, or created up to its record, when the server stopped.
                if entry.is_dir():
                    shutil.rmtree(entry, ignore_errors=True)
                else:
                    entry.unlink(missing_ok=True)
            elif entry.is_dir():
                for tmp in entry.glob(f"*{_TMP_SUFFIX}"):
                    tmp.unlink(missing_ok=True)
        return len(rows)

    def create(self, doc: dict[str, Any], samples: np.ndarray, sample_rate: int) -> None:
        """Save a new take's decoded speech, then its record (a crash in between leaves a folder `recover` drops)."""
        folder = self.folder(doc["id"])
        folder.mkdir()
        try:
            write_wav(folder / AUDIO_FILE, samples, sample_rate)
            with self._transaction() as db:
                db.execute("INSERT INTO takes (id, created, status, doc) VALUES (?, ?, ?, ?)",
                           (doc["id"], doc["created"], doc["status"], json.dumps(doc)))
        except BaseException:
            shutil.rmtree(folder, ignore_errors=True)
            raise

    def get(self, take_id: str) -> dict[str, Any] | None:
        if not valid_take_id(take_id):
            return None
        with self._lock:
            row = self._db.execute("SELECT doc FROM takes WHERE id = ?", (take_id,)).fetchone()
        return None if row is None else json.loads(row[0])

    def all_takes(self) -> list[dict[str, Any]]:
        with self._lock:
            rows = self._db.execute("SELECT doc FROM takes ORDER BY created DESC, id DESC").fetchall()
        return [json.loads(r[0]) for r in rows]

    def update(self, take_id: str, **changes: Any) -> dict[str, Any] | None:
        """Merge `changes` into the record; None when the take no longer exists."""
        with self._transaction() as db:
            row = db.execute("SELECT doc FROM takes WHERE id = ?", (take_id,)).fetchone()
            if row is None:
                return None
            doc = json.loads(row[0]) | changes
            db.execute("UPDATE takes SET status = ?, doc = ? WHERE id = ?", (doc["status"], json.dumps(doc), take_id))
        return doc

    def delete(self, take_id: str) -> bool:
        with self._transaction() as db:
            gone = db.execute("DELETE FROM takes WHERE id = ?", (take_id,)).rowcount > 0
        if gone:
            shutil.rmtree(self.folder(take_id), ignore_errors=True)
        return gone
