"""The takes API of notes/takes_api.md end to end: upload, progress events, motion, BVH, audio, list, delete."""

from __future__ import annotations

import io
import json
import math
import time
import wave

import jsonschema
import numpy as np
import pytest

from gesticulate.formats.bvh import parse_bvh
from gesticulate.paths import SHARED_DIR
from gesticulate.server.store import TAKE_ID
from tests.server.helpers import SENTENCE, post_take, resample_linear, wait_finished, wav_bytes, wav_samples

TAKE_KEYS = {"id", "status", "stage", "progress", "error", "created", "finished", "filename", "duration", "frames", "fps",
             "style", "transcript", "gamma_requested", "gamma", "inverted_prompt", "seed", "words", "segments", "timings"}


@pytest.fixture(scope="module")
def client(shared_client):
    return shared_client


def _workers(client) -> int:
    return client.app.state.settings.workers


@pytest.fixture(scope="module")
def made(client, speech):
    """One take made through recognition (no transcript), with a style, followed over its event stream."""
    t0 = time.perf_counter()
    r = post_take(client, speech, filename="../../hello world.wav", style="excited", seed=3)
    answered_s = time.perf_counter() - t0
    assert r.status_code == 202, r.text
    take = r.json()
    events = []
    with client.stream("GET", f"/api/takes/{take['id']}/events") as stream:
        assert stream.headers["content-type"].startswith("text/event-stream")
        name = None
        for line in stream.iter_lines():
            if line.startswith("event: "):
                name = line[7:]
            elif line.startswith("data: "):
                events.append((name, json.loads(line[6:])))
    return take, events, answered_s


def test_post_answers_202_at_once_with_a_queued_take(made, speech):
    take, _, answered_s = made
    samples, rate = wav_samples(speech)
    assert set(take) == TAKE_KEYS
    assert TAKE_ID.fullmatch(take["id"])
    assert take["status"] == "queued" and take["style"] == "excited" and take["seed"] == 3
    assert take["filename"] == "hello world.wav"  # display only: no path part survives
    # The upload is decoded before answering (so bad audio gets its 4xx), the synthesis is not.
    assert answered_s < 2.0 and abs(take["duration"] - len(samples) / rate) < 0.01


def test_events_report_progress_then_done(made):
    _, events, _ = made
    names = [n for n, _ in events]
    assert names[-1] == "done" and set(names[:-1]) == {"progress"} and len(names) >= 3
    fractions = [d["fraction"] for n, d in events if n == "progress"]
    assert fractions == sorted(fractions) and all(0.0 <= f <= 1.0 for f in fractions)
    stages = [d["stage"] for n, d in events if n == "progress"]
    order = ["decode", "transcribe", "retrieve", "generate", "blend", "save"]
    assert [order.index(s) for s in stages] == sorted(order.index(s) for s in stages)
    assert all(0.0 <= d["stage_fraction"] <= 1.0 for n, d in events if n == "progress")
    final = events[-1][1]
    assert final["status"] == "done" and final["progress"] == 1.0


def test_events_of_a_finished_take_end_at_once(client, made):
    take_id = made[0]["id"]
    t0 = time.perf_counter()
    body = client.get(f"/api/takes/{take_id}/events").text
    assert time.perf_counter() - t0 < 1.0
    assert body.startswith("event: done\n")


def test_the_take_is_complete(client, made):
    take = client.get(f"/api/takes/{made[0]['id']}").json()
    assert take["status"] == "done" and take["error"] is None and take["finished"]
    assert take["frames"] == math.ceil(take["duration"] * 30 - 1e-6) and take["fps"] == 30
    assert take["words"] >= 3 and isinstance(take["segments"], int)
    assert take["gamma"] is not None and take["inverted_prompt"]
    assert set(take["timings"]) >= {"decode", "transcribe", "retrieve", "generate", "blend", "save"}


def test_motion_follows_the_schema(client, made):
    take_id = made[0]["id"]
    r = client.get(f"/api/takes/{take_id}/motion")
    assert r.headers["content-type"] == "application/json"
    doc = r.json()
    jsonschema.validate(doc, json.loads((SHARED_DIR / "motion.schema.json").read_text()))
    take = client.get(f"/api/takes/{take_id}").json()
    assert len(doc["frames"]) == take["frames"] and len(doc["words"]) == take["words"]


def test_bvh_is_a_download_that_parses(client, made):
    take_id = made[0]["id"]
    r = client.get(f"/api/takes/{take_id}/bvh")
    assert r.headers["content-disposition"] == f'attachment; filename="{take_id}.bvh"'
    assert r.headers["x-content-type-options"] == "nosniff"
    bvh = parse_bvh(r.text)
    assert bvh.num_frames == client.get(f"/api/takes/{take_id}").json()["frames"]
    assert bvh.skeleton.num_joints == 52


def test_audio_is_the_decoded_speech_as_16k_mono_wav(client, made, speech):
    r = client.get(f"/api/takes/{made[0]['id']}/audio")
    assert r.headers["content-type"] == "audio/wav"
    assert r.content != speech
    with wave.open(io.BytesIO(r.content)) as w:
        assert (w.getframerate(), w.getnchannels(), w.getsampwidth()) == (16000, 1, 2)
        seconds = w.getnframes() / 16000
    assert abs(seconds - made[0]["duration"]) < 1e-3
    # Frame i of the motion is time i / fps of this WAV: the frames cover it and no more.
    assert math.ceil(seconds * 30 - 1e-6) == client.get(f"/api/takes/{made[0]['id']}").json()["frames"]


def test_an_uploaded_wav_is_never_served_back_as_is(client, speech):
    samples, rate = wav_samples(speech)
    x = resample_linear(samples, rate, 48000)
    upload = wav_bytes(np.stack([x, x], axis=1), 48000)
    r = post_take(client, upload, filename="x.wav", transcript=SENTENCE)
    assert r.status_code == 202
    audio = client.get(f"/api/takes/{r.json()['id']}/audio")
    with wave.open(io.BytesIO(audio.content)) as w:
        assert (w.getframerate(), w.getnchannels()) == (16000, 1)
    assert wait_finished(client, r.json()["id"])["status"] == "done"


def test_motion_of_an_unfinished_take_is_409(client, speech):
    ids = [post_take(client, speech, transcript=SENTENCE).json()["id"] for _ in range(_workers(client) + 1)]
    last = ids[-1]  # waits behind the others
    for suffix in ("motion", "bvh"):
        answer = client.get(f"/api/takes/{last}/{suffix}")
        assert answer.status_code == 409 and "not finished" in answer.json()["detail"]
    assert client.get(f"/api/takes/{last}/audio").status_code == 200  # the speech is there from the start
    for take_id in ids:
        assert wait_finished(client, take_id)["status"] == "done"


def test_list_is_newest_first(client, made):
    takes = client.get("/api/takes").json()["takes"]
    assert takes and made[0]["id"] in {t["id"] for t in takes}
    keys = [(t["created"], t["id"]) for t in takes]
    assert keys == sorted(keys, reverse=True)


def test_delete_a_queued_take_and_refuse_a_running_one(client, speech):
    ids = [post_take(client, speech, transcript=SENTENCE).json()["id"] for _ in range(_workers(client) + 1)]
    first, last = ids[0], ids[-1]
    deadline = time.monotonic() + 30
    while client.get(f"/api/takes/{first}").json()["status"] != "running" and time.monotonic() < deadline:
        time.sleep(0.02)
    r = client.delete(f"/api/takes/{first}")
    assert r.status_code == 409 and "being made" in r.json()["detail"]
    assert client.get(f"/api/takes/{last}").json()["status"] == "queued"
    assert client.delete(f"/api/takes/{last}").status_code == 204
    assert client.get(f"/api/takes/{last}").status_code == 404
    for take_id in ids[:-1]:
        assert wait_finished(client, take_id)["status"] == "done"
    settings = client.app.state.settings
    assert client.get("/api/health").json()["queue"] == {"running": 0, "queued": 0,
                                                         "capacity": settings.workers + settings.queue_size}


def test_delete(client, speech):
    r = post_take(client, speech, transcript=SENTENCE)
    take_id = r.json()["id"]
    wait_finished(client, take_id)
    home = client.app.state.settings.home
    assert (home / "takes" / take_id).is_dir()
    assert client.delete(f"/api/takes/{take_id}").status_code == 204
    assert client.get(f"/api/takes/{take_id}").status_code == 404
    assert not (home / "takes" / take_id).exists()
    assert client.delete(f"/api/takes/{take_id}").status_code == 404
