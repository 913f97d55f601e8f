"""The take store: records in SQLite (WAL), files written atomically, recovery after a crash."""

from __future__ import annotations

import sqlite3
import wave

import numpy as np
import pytest

from gesticulate.server.store import (
    AUDIO_FILE,
    BVH_FILE,
    INTERRUPTED,
    MOTION_FILE,
    TakeStore,
    new_take_id,
    utc_now,
    valid_take_id,
    write_atomic,
    write_take_files,
)


def _doc(take_id: str, status: str = "queued") -> dict:
    return {"id": take_id, "status": status, "created": utc_now(), "error": None}


def test_ids_are_valid_and_path_like_ones_are_not():
    ids = {new_take_id() for _ in range(200)}
    assert len(ids) == 200 and all(valid_take_id(i) for i in ids)
    for bad in ("../../etc/passwd", "t_../x", "t_ABCDEF", "t_abc", "t_abcdef/..", "t_abcdef\0", "", "t_" + "a" * 41):
        assert not valid_take_id(bad)


def test_database_is_in_wal_mode(tmp_path):
    TakeStore(tmp_path).close()
    with sqlite3.connect(tmp_path / "takes.sqlite3") as db:
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_create_finish_and_delete(tmp_path):
    store = TakeStore(tmp_path)
    take_id = new_take_id()
    store.create(_doc(take_id), np.linspace(-1, 1, 1600, dtype=np.float32), 16000)
    with wave.open(str(store.file(take_id, AUDIO_FILE))) as w:
        assert (w.getnframes(), w.getframerate(), w.getsampwidth()) == (1600, 16000, 2)
    write_take_files(store.folder(take_id), {"fps": 30, "frames": []}, "HIERARCHY\n")
    store.update(take_id, status="done", frames=0)
    assert store.get(take_id)["status"] == "done" and store.get(take_id)["frames"] == 0
    assert store.file(take_id, MOTION_FILE).read_text() == '{"fps":30,"frames":[]}'
    assert store.file(take_id, BVH_FILE).read_text() == "HIERARCHY\n"
    assert store.delete(take_id) and store.get(take_id) is None and not store.folder(take_id).exists()


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "motion.json"
    target.write_text("old")

    def broken(tmp):
        tmp.write_text("half")
        raise OSError("disk full")

    with pytest.raises(OSError):
        write_atomic(target, broken)
    assert target.read_text() == "old" and list(tmp_path.iterdir()) == [target]


def test_recover_fails_interrupted_takes_and_drops_stray_files(tmp_path):
    store = TakeStore(tmp_path)
    done, running, queued = new_take_id(), new_take_id(), new_take_id()
    for take_id in (done, running, queued):
        store.create(_doc(take_id), np.zeros(1600, np.float32), 16000)
    write_take_files(store.folder(done), {"frames": []}, "BVH")
    store.update(done, status="done")
    store.update(running, status="running")
    (store.folder(running) / "motion.json.tmp").write_text("{half")  # killed while writing
    orphan = store.takes_dir / new_take_id()  # folder made, record not yet: killed in between
    orphan.mkdir()
    store.close()

    store = TakeStore(tmp_path)
    assert store.recover() == 2
    for take_id in (running, queued):
        take = store.get(take_id)
        assert take["status"] == "failed" and take["error"] == INTERRUPTED and take["finished"]
    assert store.get(done)["status"] == "done"
    assert not orphan.exists() and not list(tmp_path.rglob("*.tmp"))
    assert [t["id"] for t in store.all_takes()] == sorted([done, running, queued], reverse=True)
