"""decode_audio on damaged uploads: real files (made here by PyAV from a tone) with flipped bytes, cut short,
with lying header fields or another format's header pasted on, and random bytes.

Each must decode to finite float32 mono at 16 kHz of a sane length, or raise AudioDecodeError: an FFmpeg
error, a struct.error, a MemoryError from a lying header or a hang is a bug. Derandomized, no example database.
"""

from __future__ import annotations

import re
import struct
from functools import cache

import numpy as np
from hypothesis import event, example, given
from hypothesis import strategies as st

from gesticulate.audio.decode import AudioDecodeError, decode_audio
from tests.audio.test_decode import encode, sine
from tests.fuzz.settings import fuzz_settings

# name: container, codec, sample format (None: the encoder's first)
FORMATS = {
    "wav-s16": ("wav", "pcm_s16le", None),
    "wav-s24": ("wav", "pcm_s24le", None),
    "wav-f32": ("wav", "pcm_f32le", None),
    "mp3": ("mp3", "libmp3lame", "fltp"),
    "ogg-opus": ("ogg", "libopus", None),
    "webm-opus": ("webm", "libopus", None),
    "m4a": ("ipod", "aac", None),
}
SECONDS = 0.5
# The lowest source rate decode_audio accepts is 2 kHz and no format here holds more than one sample per
# byte at it, so 16 kHz output has at most 8 samples per input byte; the slack covers codec frames.
SAMPLES_PER_BYTE = 8
SLACK_SAMPLES = 16000


@cache
def original(name: str) -> bytes:
    container, codec, sample_format = FORMATS[name]
    return encode(sine(48000, SECONDS), 48000, container, codec, sample_format)


def wav_data_start(data: bytes) -> int:
    return data.index(b"data") + 8


# Values a corrupt or hostile header field holds: zero, one, all ones, sign bits, a huge count.
LIES = (0, 1, 2, 3, 255, 0x7FFF, 0xFFFF, 0x7FFFFFFF, 0x80000000, 0xFFFFFFFF, 48000, 10**9)


@st.composite
def damaged(draw: st.DrawFn) -> bytes:
    data = bytearray(original(draw(st.sampled_from(sorted(FORMATS)))))
    for _ in range(draw(st.integers(1, 3))):
        if not data:
            break
        kind = draw(st.sampled_from(["flip", "field", "truncate", "splice", "cut", "repeat", "noise"]))
        # Headers are where a damaged byte does the most: aim half the changes at the first 256 bytes.
        at = draw(st.one_of(st.integers(0, min(len(data), 256) - 1), st.integers(0, len(data) - 1)))
        if kind == "flip":
            data[at] ^= draw(st.integers(1, 255))
        elif kind == "field":
            fmt = draw(st.sampled_from(["<I", ">I", "<H", ">H"]))
            size = struct.calcsize(fmt)
            value = draw(st.sampled_from(LIES)) % (1 << (8 * size))
            data[at : at + size] = struct.pack(fmt, value)
        elif kind == "truncate":
            data = data[:at]
        elif kind == "splice":  # another format's header on this body, or this header on another body
            other = original(draw(st.sampled_from(sorted(FORMATS))))
            data = bytearray(other[:at] + data[at:]) if draw(st.booleans()) else data[:at] + other[at:]
        elif kind == "cut":
            del data[at : at + draw(st.integers(1, 4096))]
        elif kind == "repeat":
            data[at:at] = data[at : at + draw(st.integers(1, 4096))]
        else:
            noise = draw(st.binary(min_size=1, max_size=64))
            data[at : at + len(noise)] = noise
    return bytes(data)


def decode_or_reject(data: bytes, max_seconds: float | None) -> None:
    try:
        audio = decode_audio(data, max_seconds=max_seconds)
    except AudioDecodeError as e:
        event("rejected", re.sub(r"[0-9.]+", "N", str(e).split(" (")[0]))
        return
    event("decoded", audio.codec)
    s = audio.samples
    assert s.dtype == np.float32 and s.ndim == 1 and audio.sample_rate == 16000
    assert np.all(np.isfinite(s)) and float(np.max(np.abs(s))) <= 1.5
    assert audio.duration >= 0.1
    assert len(s) <= SAMPLES_PER_BYTE * len(data) + SLACK_SAMPLES
    if max_seconds is not None:
        assert len(s) <= np.ceil(max_seconds * 16000)


def with_wav_field(name: str, offset: int, value: bytes) -> bytes:
    data = original(name)
    return data[:offset] + value + data[offset + len(value) :]


def latin1_tagged_wav() -> bytes:
    """A WAV whose INFO title is Latin-1, as old Windows software writes it."""
    title = "Caf\xe9 \xe0 l'\xe9t\xe9".encode("latin-1")
    info = b"INFO" + b"INAM" + struct.pack("<I", len(title)) + title + b"\0" * (len(title) % 2)
    body = b"WAVE" + b"LIST" + struct.pack("<I", len(info)) + info + original("wav-s16")[12:]
    return b"RIFF" + struct.pack("<I", len(body)) + body


def float_wav_with(*values: float) -> bytes:
    at = wav_data_start(original("wav-f32"))
    return with_wav_field("wav-f32", at, struct.pack(f"<{len(values)}f", *values))


MAX_SECONDS = st.sampled_from([None, None, 0.3, 2.0])


@fuzz_settings(1200)
@given(data=damaged(), max_seconds=MAX_SECONDS)
# Found by this test; each escaped as another exception, hung, or returned bad samples before the fix:
@example(data=latin1_tagged_wav(), max_seconds=None)  # UnicodeDecodeError from PyAV reading the tags
@example(data=with_wav_field("wav-s16", 20, b"\x34\x12"), max_seconds=None)  # unknown codec: AttributeError
@example(data=with_wav_field("wav-s16", 24, struct.pack("<I", 1)), max_seconds=None)  # 1 Hz: 1.5 GB of samples, 8 s
@example(data=float_wav_with(float("nan"), 1e30), max_seconds=None)  # NaN and 1e30 samples came back
def test_damaged_files_decode_or_raise_audio_decode_error(data: bytes, max_seconds: float | None) -> None:
    decode_or_reject(data, max_seconds)


def test_the_originals_decode() -> None:
    # The mutations start from working files; a broken encoder here would leave the fuzzing testing nothing.
    for name in FORMATS:
        assert abs(decode_audio(original(name)).duration - SECONDS) < 0.05, name


MAGIC = (b"", b"RIFF\x24\x10\x00\x00WAVEfmt ", b"OggS\x00\x02", b"ID3\x03\x00\x00", b"\xff\xfb\x90\x64", b"\x1aE\xdf\xa3",
         b"\x00\x00\x00\x18ftypM4A ", b"fLaC\x00\x00\x00\x22")


def magic_prefixed() -> st.SearchStrategy[bytes]:
    """Random bytes after a format's signature, so that probing picks a demuxer and parsing goes further."""
    return st.tuples(st.sampled_from(MAGIC), st.binary(max_size=4096)).map(b"".join)


@st.composite
def wav_headers(draw: st.DrawFn) -> bytes:
    """A RIFF/WAVE header whose every field is drawn, then random bytes: the lying-header case."""
    u16, u32 = st.integers(0, 0xFFFF), st.one_of(st.sampled_from(LIES), st.integers(0, 0xFFFFFFFF))
    payload = draw(st.binary(max_size=8192))
    fmt = struct.pack("<HHIIHH", draw(st.sampled_from([1, 3, 6, 7, 0x11, 0xFFFE]) | u16), draw(u16), draw(u32), draw(u32),
                      draw(u16), draw(st.sampled_from([8, 16, 24, 32, 64]) | u16))
    chunks = b"fmt " + struct.pack("<I", len(fmt)) + fmt + b"data" + struct.pack("<I", draw(u32)) + payload
    return b"RIFF" + struct.pack("<I", draw(u32)) + b"WAVE" + chunks


@fuzz_settings(600)
@given(
    data=st.one_of(st.binary(min_size=1, max_size=4096), magic_prefixed(), wav_headers()),
    max_seconds=MAX_SECONDS,
)
def test_random_bytes_decode_or_raise_audio_decode_error(data: bytes, max_seconds: float | None) -> None:
    decode_or_reject(data, max_seconds)
