"""Real audio for the server tests (espeak-ng speech, numpy tones, PyAV encodings) and small client helpers."""

from __future__ import annotations

import io
import struct
import subprocess
import time
from typing import Any

import av
import numpy as np

SENTENCE = "Hello there, I am very happy to see you today."
SHARED_UPLOAD_LIMIT = 8 * 1024 * 1024  # the shared test app's upload limit


def espeak(text: str = SENTENCE, speed: int = 160) -> bytes:
    """espeak-ng's WAV for `text` (22.05 kHz mono 16-bit)."""
    return subprocess.run(["espeak-ng", "-s", str(speed), "--stdout", text], check=True, capture_output=True).stdout


def wav_samples(data: bytes) -> tuple[np.ndarray, int]:
    """Float mono samples and rate of a 16-bit PCM WAV."""
    import wave

    with wave.open(io.BytesIO(data)) as w:
        rate, n, width, channels = w.getframerate(), w.getnframes(), w.getsampwidth(), w.getnchannels()
        assert width == 2
        pcm = np.frombuffer(w.readframes(n), "<i2").reshape(-1, channels)
    return pcm.mean(axis=1).astype(np.float32) / 32768.0, rate


def resample_linear(x: np.ndarray, rate: int, target: int) -> np.ndarray:
    n = round(len(x) * target / rate)
    return np.interp(np.arange(n) * rate / target, np.arange(len(x)), x).astype(np.float32)


def wav_bytes(samples: np.ndarray, rate: int, fmt: str = "s16") -> bytes:
    """A RIFF WAV of (n,) or (n, channels) float samples as 16-bit, 24-bit PCM or 32-bit float ("s16", "s24", "f32")."""
    x = samples.reshape(len(samples), -1).astype(np.float64)
    channels = x.shape[1]
    if fmt == "f32":
        tag, width, data = 3, 4, x.astype("<f4").tobytes()
    elif fmt == "s24":
        ints = (np.clip(x, -1, 1) * (2**23 - 1)).round().astype("<i4")
        tag, width, data = 1, 3, ints.view(np.uint8).reshape(-1, 4)[:, :3].tobytes()
    else:
        tag, width, data = 1, 2, (np.clip(x, -1, 1) * 32767).round().astype("<i2").tobytes()
    fmt_chunk = struct.pack("<HHIIHH", tag, channels, rate, rate * channels * width, channels * width, 8 * width)
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt_chunk)) + fmt_chunk + b"data" + struct.pack("<I", len(data)) + data
    return b"RIFF" + struct.pack("<I", len(body)) + body


def tone(seconds: float, rate: int = 16000, freq: float = 220.0) -> np.ndarray:
    t = np.arange(int(seconds * rate)) / rate
    return (0.3 * np.sin(2 * np.pi * freq * t)).astype(np.float32)


def encode(samples: np.ndarray, rate: int, container: str, codec: str, out_rate: int = 48000, bit_rate: int = 24000) -> bytes:
    """Mono float samples encoded with PyAV, in memory (e.g. webm/libopus as MediaRecorder sends)."""
    buf = io.BytesIO()
    with av.open(buf, "w", format=container) as out:
        stream = out.add_stream(codec, rate=out_rate, layout="mono")
        stream.bit_rate = bit_rate
        resampler = av.AudioResampler(format=stream.codec_context.format.name, layout="mono", rate=out_rate)
        step = 1024
        for i in range(0, len(samples), step):
            frame = av.AudioFrame.from_ndarray(samples[None, i:i + step].astype(np.float32), format="flt", layout="mono")
            frame.sample_rate = rate
            for f in resampler.resample(frame):
                out.mux(stream.encode(f))
        for f in resampler.resample(None):
            out.mux(stream.encode(f))
        out.mux(stream.encode(None))
    return buf.getvalue()


def post_take(client: Any, audio: bytes, filename: str = "speech.wav", content_type: str = "audio/wav", **fields: Any) -> Any:
    data = {k: str(v) for k, v in fields.items() if v is not None}
    return client.post("/api/takes", files={"audio": (filename, audio, content_type)}, data=data)


def wait_finished(client: Any, take_id: str, timeout: float = 60.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        take = client.get(f"/api/takes/{take_id}").json()
        if take["status"] in ("done", "failed"):
            return take
        time.sleep(0.1)
    raise AssertionError(f"take {take_id} not finished after {timeout} s")
