"""Issue #8: every bad input to POST /api/takes gets a clear JSON answer with the right status, never a crash.

One test per row of the table in docs/RELIABILITY.md. Accepted inputs are made into real takes (real
synthesis on short audio; a transcript is given where recognition is not the point, to keep it quick).
"""

from __future__ import annotations

import asyncio
import math
from urllib.parse import unquote

import numpy as np
import pytest

from tests.server.helpers import SENTENCE, encode, post_take, resample_linear, tone, wait_finished, wav_bytes, wav_samples
from tests.server.helpers import SHARED_UPLOAD_LIMIT as LIMIT


@pytest.fixture(scope="module")
def client(shared_client):
    return shared_client


@pytest.fixture(scope="module")
def voice(speech):
    """The speech as float samples at its own rate."""
    return wav_samples(speech)


def refused(client, record, row, response, status, words):
    record(row, response)
    assert response.status_code == status, response.text
    detail = response.json()["detail"]
    assert isinstance(detail, str) and words in detail, detail
    assert "Traceback" not in response.text
    assert client.get("/api/health").json()["status"] == "ok"


def accepted(client, record, row, response):
    record(row, response)
    assert response.status_code == 202, response.text
    take = response.json()
    assert take["status"] == "queued"
    done = wait_finished(client, take["id"])
    assert done["status"] == "done", done
    assert done["frames"] == math.ceil(done["duration"] * 30 - 1e-6)
    assert len(client.get(f"/api/takes/{take['id']}/motion").json()["frames"]) == done["frames"]
    return done


# --- bodies and files that are not usable audio -------------------------------------------------------------------------

def test_empty_body(client, record_response):
    r = client.post("/api/takes")
    refused(client, record_response, "empty body", r, 400, "body is empty")


def test_empty_multipart_body(client, record_response):
    r = client.post("/api/takes", content=b"", headers={"content-type": "multipart/form-data; boundary=xyz"})
    refused(client, record_response, "multipart content type, 0-byte body", r, 400, "body is empty")


def test_zero_byte_audio(client, record_response):
    refused(client, record_response, "0-byte audio file", post_take(client, b""), 400, "empty")


def test_ten_ms_audio(client, record_response):
    r = post_take(client, wav_bytes(tone(0.01), 16000))
    refused(client, record_response, "10 ms of audio", r, 422, "too short")


def test_bytes_that_are_not_audio(client, record_response):
    noise = np.random.default_rng(1).integers(0, 256, 20_000, dtype=np.uint8).tobytes()
    r = post_take(client, noise, filename="speech.wav")
    refused(client, record_response, "20 kB of random bytes named .wav", r, 422, "audio")


def test_image_named_as_audio(client, record_response):
    r = post_take(client, b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 40, filename="speech.mp3", content_type="audio/mpeg")
    refused(client, record_response, "PNG header named .mp3", r, 422, "audio")


def test_text_file_as_audio(client, record_response):
    r = post_take(client, b"#!/bin/sh\nrm -rf /\n" * 50, filename="run.sh", content_type="text/x-shellscript")
    refused(client, record_response, "shell script as audio", r, 422, "audio")


def test_truncated_webm(client, record_response):
    webm = encode(tone(2.0), 16000, "webm", "libopus")
    r = post_take(client, webm[: len(webm) // 2], filename="take.webm", content_type="audio/webm")
    refused(client, record_response, "webm/opus (2 s) cut in half", r, 422, "truncated")


def test_truncated_wav(client, record_response, speech):
    # espeak-ng writes a placeholder size, so a cut WAV of it is just shorter speech; a sized WAV header is checked.
    sized = wav_bytes(wav_samples(speech)[0], 22050)
    r = post_take(client, sized[: len(sized) // 3])
    refused(client, record_response, "WAV cut to a third of its declared size", r, 422, "truncated")


def test_over_the_upload_limit(client, record_response):
    r = post_take(client, b"\0" * (LIMIT + 1))
    refused(client, record_response, f"file over the upload limit ({LIMIT // 2**20} MB + 1 B)", r, 413, "larger than")


def test_over_the_duration_limit(client, record_response):
    # 301 s at 8 kHz (4.8 MB); the default limit is 5 min.
    r = post_take(client, wav_bytes(tone(301.0, 8000), 8000))
    refused(client, record_response, "301 s of audio (limit 300 s)", r, 422, "longer than the allowed 300 s")


# --- odd but real audio: accepted ---------------------------------------------------------------------------------------

@pytest.mark.parametrize(("row", "rate", "channels", "fmt"), [
    ("8 kHz 16-bit WAV", 8000, 1, "s16"),
    ("48 kHz 16-bit WAV", 48000, 1, "s16"),
    ("stereo 44.1 kHz WAV", 44100, 2, "s16"),
    ("24-bit 48 kHz WAV", 48000, 1, "s24"),
    ("32-bit float 48 kHz WAV", 48000, 1, "f32"),
])
def test_wav_variants_are_accepted(client, record_response, voice, row, rate, channels, fmt):
    samples, source_rate = voice
    x = resample_linear(samples, source_rate, rate)
    if channels == 2:
        x = np.stack([x, 0.5 * x], axis=1)
    r = post_take(client, wav_bytes(x, rate, fmt), transcript=SENTENCE)
    take = accepted(client, record_response, row, r)
    assert abs(take["duration"] - len(samples) / source_rate) < 0.05


@pytest.mark.parametrize(("row", "container", "codec", "content_type"), [
    ("webm/opus (as MediaRecorder sends)", "webm", "libopus", "audio/webm;codecs=opus"),
    ("mp3", "mp3", "libmp3lame", "audio/mpeg"),
    ("m4a/aac", "ipod", "aac", "audio/mp4"),
    ("flac", "flac", "flac", "audio/flac"),
])
def test_encoded_speech_is_accepted(client, record_response, voice, row, container, codec, content_type):
    samples, rate = voice
    out_rate = 48000 if codec == "libopus" else 44100
    data = encode(samples, rate, container, codec, out_rate=out_rate, bit_rate=48000)
    accepted(client, record_response, row, post_take(client, data, "speech." + container, content_type, transcript=SENTENCE))


def test_silence_is_accepted(client, record_response):
    take = accepted(client, record_response, "3 s of silence", post_take(client, wav_bytes(np.zeros(48000), 16000)))
    assert take["words"] == 0


def test_noise_is_accepted(client, record_response):
    noise = np.random.default_rng(0).normal(0, 0.3, 3 * 16000)
    accepted(client, record_response, "3 s of white noise", post_take(client, wav_bytes(noise, 16000)))


# --- text fields ---------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize(("row", "style"), [
    ("10,000-character style prompt", "very excited " * 770),
    ("emoji style prompt", "😀🎉 happy 💃🕺 " * 3),
    ("mixed-language style prompt", "excited, très heureux, sehr glücklich, とても嬉しい, очень рад"),
])
def test_style_prompts_are_accepted_or_cut(client, record_response, speech, row, style):
    take = accepted(client, record_response, row, post_take(client, speech, style=style, transcript=SENTENCE))
    assert 0 < len(take["style"]) <= 200
    assert " ".join(style.split()).startswith(take["style"])


@pytest.mark.parametrize("gamma", ["1.5", "-2.5", "abc", "nan", "inf", "1e309"])
def test_gamma_out_of_range(client, record_response, speech, gamma):
    r = post_take(client, speech, gamma=gamma, style="happy")
    refused(client, record_response, f"gamma = {gamma}", r, 422, "gamma")


@pytest.mark.parametrize("gamma", ["", "-2", "1", "0.3"])
def test_gamma_in_range_or_empty_is_taken(client, speech, gamma):
    r = post_take(client, speech, gamma=gamma, style="happy", transcript=SENTENCE)
    assert r.status_code == 202, r.text
    assert r.json()["gamma_requested"] == (float(gamma) if gamma else None)
    assert wait_finished(client, r.json()["id"])["status"] == "done"


@pytest.mark.parametrize("seed", ["-1", "x", "4294967296", "1.5"])
def test_bad_seed(client, record_response, speech, seed):
    refused(client, record_response, f"seed = {seed}", post_take(client, speech, seed=seed), 422, "seed")


def test_transcript_too_long(client, record_response, speech):
    r = post_take(client, speech, transcript="word " * 5000)
    refused(client, record_response, "transcript of 25,000 characters", r, 422, "transcript")


# --- wrong requests ------------------------------------------------------------------------------------------------------

def test_json_body(client, record_response):
    r = client.post("/api/takes", json={"audio": "aGVsbG8=", "style": "happy"})
    refused(client, record_response, "JSON body", r, 415, "multipart/form-data")


def test_urlencoded_body(client, record_response):
    r = client.post("/api/takes", data={"style": "happy"})
    refused(client, record_response, "form-urlencoded body", r, 415, "multipart/form-data")


def test_raw_audio_body(client, record_response, speech):
    r = client.post("/api/takes", content=speech, headers={"content-type": "audio/wav"})
    refused(client, record_response, "raw audio body (audio/wav)", r, 415, "multipart/form-data")


def test_multipart_without_audio(client, record_response):
    r = client.post("/api/takes", files={"style": (None, "happy")})
    refused(client, record_response, "multipart without the audio field", r, 422, "speech file is missing")


def test_audio_sent_as_text_field(client, record_response):
    r = client.post("/api/takes", files={"audio": (None, "not a file")})
    refused(client, record_response, "audio sent as a text field", r, 422, "speech file is missing")


def test_malformed_multipart(client, record_response):
    r = client.post("/api/takes", content=b"--abc\r\nnonsense\r\n\r\n", headers={"content-type": "multipart/form-data"})
    refused(client, record_response, "multipart without a boundary", r, 400, "malformed")


# --- ids -----------------------------------------------------------------------------------------------------------------

BAD_IDS = ["t_20990101_000000_zzzzzz", "nope", "T_UPPER_CASE", "t_" + "a" * 60, "..", "t_..%2F..%2Fetc",
           "%2e%2e%2f%2e%2e%2fetc%2fpasswd", "..%2F..%2Fetc%2Fpasswd", "t_abc%00def"]


@pytest.mark.parametrize("take_id", BAD_IDS)
@pytest.mark.parametrize("suffix", ["", "/events", "/motion", "/bvh", "/audio"])
def test_unknown_malformed_and_path_like_ids(client, record_response, take_id, suffix):
    r = client.get(f"/api/takes/{take_id}{suffix}")
    if suffix == "":
        record_response(f"GET /api/takes/{take_id}", r)
    assert r.status_code == 404
    assert "root:" not in r.text


def test_path_traversal_literal(client, record_response):
    r = client.get("/api/takes/../../etc/passwd")
    record_response("GET /api/takes/../../etc/passwd", r)
    assert r.status_code == 404 and "root:" not in r.text


@pytest.mark.parametrize("take_id", BAD_IDS)
def test_delete_bad_ids(client, take_id):
    # An id that is ".." or decodes to one with a "/" is another path, not a take: DELETE is not allowed there (405).
    other_path = take_id == ".." or "/" in unquote(take_id)
    assert client.delete(f"/api/takes/{take_id}").status_code == (405 if other_path else 404)


# --- the body as it streams in: size limit and disconnects (raw ASGI, so the test controls every chunk) ----------------

def _multipart(audio: bytes, boundary: str = "b0undary") -> bytes:
    return (f"--{boundary}\r\nContent-Disposition: form-data; name=\"audio\"; filename=\"a.wav\"\r\n"
            f"Content-Type: audio/wav\r\n\r\n").encode() + audio + f"\r\n--{boundary}--\r\n".encode()


def _asgi_post(app, body: bytes, chunk: int, *, disconnect_at: int | None = None, content_length: bool = False):
    """POST /api/takes chunk by chunk; returns (status or None, chunks the app read)."""
    chunks = [body[i:i + chunk] for i in range(0, len(body), chunk)]
    headers = [(b"content-type", b"multipart/form-data; boundary=b0undary")]
    if content_length:
        headers.append((b"content-length", str(len(body)).encode()))
    scope = {"type": "http", "asgi": {"version": "3.0"}, "http_version": "1.1", "method": "POST", "scheme": "http",
             "path": "/api/takes", "raw_path": b"/api/takes", "query_string": b"", "root_path": "", "headers": headers,
             "client": ("127.0.0.1", 50000), "server": ("testserver", 80)}
    read = 0
    sent: list[dict] = []

    async def receive():
        nonlocal read
        if read == disconnect_at or read >= len(chunks):
            return {"type": "http.disconnect"}
        read += 1
        return {"type": "http.request", "body": chunks[read - 1], "more_body": read < len(chunks)}

    async def send(message):
        sent.append(message)

    asyncio.run(app(scope, receive, send))
    status = next((m["status"] for m in sent if m["type"] == "http.response.start"), None)
    return status, read, len(chunks)


def test_streamed_body_over_the_limit_is_cut_off(client, record_response):
    """No Content-Length (chunked upload): the counter stops it at the limit, without reading the rest."""
    status, read, total = _asgi_post(client.app, _multipart(b"\1" * (2 * LIMIT)), 64 * 1024)
    assert status == 413
    assert read <= LIMIT // (64 * 1024) + 2 < total


def test_client_that_disconnects_mid_upload_leaves_nothing(client, speech):
    home = client.app.state.settings.home
    before_takes = client.get("/api/takes").json()["takes"]
    before_files = sorted(p.name for p in (home / "takes").iterdir())
    status, read, total = _asgi_post(client.app, _multipart(speech), 4096, disconnect_at=5, content_length=True)
    assert read == 5 < total
    assert status in (None, 400)
    assert client.get("/api/takes").json()["takes"] == before_takes
    assert sorted(p.name for p in (home / "takes").iterdir()) == before_files
    assert not list(home.rglob("*.tmp"))
