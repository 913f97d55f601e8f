"""Decode any audio a user can upload (wav, mp3, ogg/opus, webm/opus, m4a/aac, ...) to float32 mono.

Everything runs in-process through PyAV (FFmpeg's libraries in the wheel), so no ffmpeg binary is
needed. Errors a user can cause (not audio, no audio stream, corrupt or truncated data, too short,
too long) raise `AudioDecodeError`, a `ValueError`, with a message that can be shown to them.
The samples that come back are always finite and in [-1, 1].
"""

from __future__ import annotations

import io
import struct
from dataclasses import dataclass
from pathlib import Path

import av
import numpy as np

DEFAULT_SAMPLE_RATE = 16000
MIN_SECONDS = 0.1
# A header's duration and the decoded one may differ by codec padding or a bitrate estimate;
# a gap beyond this is a file cut short.
_TRUNCATION_TOLERANCE_S = 0.5
_TRUNCATION_TOLERANCE_FRACTION = 0.1
_WAV_PLACEHOLDER_SIZE = 0x7FFF0000
# Sample rates any real recording uses (8 kHz telephony to 768 kHz studio PCM), with slack below. A header
# that claims 1 Hz would otherwise turn a small upload into gigabytes of 16 kHz samples.
_MIN_SOURCE_RATE = 2000
_MAX_SOURCE_RATE = 768000


class AudioDecodeError(ValueError):
    """The data cannot be decoded as usable audio; the message says why, in user-facing words."""


@dataclass(frozen=True)
class DecodedAudio:
    samples: np.ndarray  # float32, mono, finite, in [-1, 1]
    sample_rate: int
    container: str  # FFmpeg's demuxer name, e.g. "wav", "mp3", "ogg", "matroska,webm", "mov,mp4,m4a,3gp,3g2,mj2"
    codec: str  # e.g. "pcm_s16le", "mp3float", "opus", "aac"
    source_sample_rate: int
    source_channels: int

    @property
    def duration(self) -> float:
        return len(self.samples) / self.sample_rate


def decode_audio(
    data: bytes | Path,
    *,
    sample_rate: int = DEFAULT_SAMPLE_RATE,
    max_seconds: float | None = None,
    min_seconds: float = MIN_SECONDS,
) -> DecodedAudio:
    """Decode the first audio stream of `data` (bytes or a file path) to float32 mono at `sample_rate`.

    Channels are averaged (a signal identical on every channel keeps its level). `max_seconds` is
    enforced while decoding, so an over-long upload is rejected without decoding all of it.
    """
    if sample_rate <= 0:
        raise ValueError(f"sample_rate must be positive, got {sample_rate}")
    if isinstance(data, bytes | bytearray | memoryview):
        if len(data) == 0:
            raise AudioDecodeError("the file is empty")
        raw = bytes(data)
        source: str | io.BytesIO = io.BytesIO(raw)
        declared_wav_s = _wav_declared_seconds(io.BytesIO(raw))
    else:
        path = Path(data)
        if not path.is_file():
            raise FileNotFoundError(path)
        if path.stat().st_size == 0:
            raise AudioDecodeError("the file is empty")
        source = str(path)
        with path.open("rb") as f:
            declared_wav_s = _wav_declared_seconds(f)
    try:
        # Tags are often not UTF-8 (Latin-1 ID3 in old MP3s): they must not make the audio unreadable.
        container = av.open(source, mode="r", metadata_errors="replace")
    except av.FFmpegError as e:
        raise AudioDecodeError(f"not a recognised audio file, or it is corrupt or truncated ({_reason(e)})") from e
    with container:
        return _decode_container(container, sample_rate, max_seconds, min_seconds, declared_wav_s)


def _decode_container(
    container: av.container.InputContainer,
    sample_rate: int,
    max_seconds: float | None,
    min_seconds: float,
    declared_wav_s: float | None,
) -> DecodedAudio:
    if not container.streams.audio:
        raise AudioDecodeError("the file has no audio stream")
    stream = container.streams.audio[0]
    if stream.codec_context is None:  # FFmpeg has no decoder for it (or the header names no known codec)
        raise AudioDecodeError("the audio is in a codec that cannot be decoded")
    codec = stream.codec_context.name
    source_rate = int(stream.codec_context.sample_rate or stream.sample_rate or 0)
    channels = int(stream.codec_context.channels or 0)
    if source_rate:
        _check_rate(source_rate)
    # Keep the source layout: we average the channels ourselves (FFmpeg's downmix weights depend on the layout).
    resampler = av.AudioResampler(format="fltp", rate=sample_rate)
    limit = None if max_seconds is None else int(np.ceil(max_seconds * sample_rate))
    chunks: list[np.ndarray] = []
    count = 0
    try:
        for frame in container.decode(stream):
            channels = channels or len(frame.layout.channels)
            source_rate = source_rate or frame.sample_rate
            _check_rate(frame.sample_rate)
            for out in resampler.resample(frame):
                count += _append_mono(out, chunks)
            if limit is not None and count > limit:
                raise AudioDecodeError(f"the audio is longer than the allowed {max_seconds:g} s")
        for out in resampler.resample(None):
            count += _append_mono(out, chunks)
    except AudioDecodeError:
        raise
    except av.FFmpegError as e:
        raise AudioDecodeError(f"the audio data is corrupt or truncated ({_reason(e)})") from e
    except ValueError as e:  # PyAV's resampler: a frame whose rate or channels differ from the first ones
        raise AudioDecodeError(f"the audio changes its sample rate or channels midway ({e})") from e
    if limit is not None and count > limit:
        raise AudioDecodeError(f"the audio is longer than the allowed {max_seconds:g} s")
    samples = np.concatenate(chunks) if chunks else np.zeros(0, np.float32)
    # Float codecs (float PCM, and the MP3/AAC decoders on damaged data) can put out any value.
    if not np.all(np.isfinite(samples)):
        raise AudioDecodeError("the audio data is corrupt (it holds samples that are not numbers)")
    # A loud float source is scaled down to full scale rather than clipped: its peaks keep their shape.
    peak = float(np.abs(samples).max()) if len(samples) else 0.0
    if peak > 1.0:
        samples /= peak
    decoded_s = len(samples) / sample_rate
    if decoded_s < min_seconds:
        if len(samples) == 0:
            raise AudioDecodeError("the file contains no audio samples")
        raise AudioDecodeError(f"the audio is too short ({decoded_s:.3f} s, at least {min_seconds:g} s)")
    declared_s = declared_wav_s if declared_wav_s is not None else _declared_seconds(container, stream)
    tolerance = max(_TRUNCATION_TOLERANCE_S, _TRUNCATION_TOLERANCE_FRACTION * (declared_s or 0.0))
    if declared_s is not None and declared_s - decoded_s > tolerance:
        raise AudioDecodeError(
            f"the audio is truncated: its header says {declared_s:.2f} s but only {decoded_s:.2f} s could be decoded"
        )
    return DecodedAudio(samples, sample_rate, container.format.name, codec, source_rate, channels)


def _check_rate(rate: int) -> None:
    if not _MIN_SOURCE_RATE <= rate <= _MAX_SOURCE_RATE:
        raise AudioDecodeError(
            f"the audio claims a sample rate of {rate} Hz (expected {_MIN_SOURCE_RATE} to {_MAX_SOURCE_RATE} Hz): it is corrupt"
        )


def _append_mono(frame: av.AudioFrame, chunks: list[np.ndarray]) -> int:
    planes = frame.to_ndarray()  # (channels, samples) for the planar format
    if planes.shape[1] == 0:
        return 0
    mono = planes[0] if planes.shape[0] == 1 else planes.mean(axis=0)
    chunks.append(np.ascontiguousarray(mono, dtype=np.float32))
    return planes.shape[1]


def _declared_seconds(container: av.container.InputContainer, stream: av.audio.stream.AudioStream) -> float | None:
    """The duration the header claims, when it claims one (WebM from MediaRecorder, raw streams do not)."""
    if stream.duration is not None and stream.time_base is not None and stream.duration > 0:
        return float(stream.duration * stream.time_base)
    if container.duration is not None and container.duration > 0:
        return container.duration / av.time_base
    return None


def _wav_declared_seconds(f: io.BufferedIOBase | io.BytesIO) -> float | None:
    """The duration a RIFF/WAVE header's data chunk claims, or None if this is not a WAV with a usable size.

    FFmpeg sizes a WAV by the bytes present, so a cut-off upload would pass silently without this.
    Streaming writers (espeak-ng --stdout, sox to a pipe) put 0 or a huge placeholder such as
    0x7FFFF000 or 0xFFFFFFFF as the size; those claim nothing.
    """
    head = f.read(12)
    if len(head) < 12 or head[:4] != b"RIFF" or head[8:12] != b"WAVE":
        return None
    byte_rate = 0
    while True:
        chunk = f.read(8)
        if len(chunk) < 8:
            return None
        chunk_id, size = chunk[:4], struct.unpack("<I", chunk[4:])[0]
        if chunk_id == b"fmt ":
            fmt = f.read(size + (size & 1))
            if len(fmt) >= 12:
                byte_rate = struct.unpack("<I", fmt[8:12])[0]
        elif chunk_id == b"data":
            if byte_rate <= 0 or size == 0 or size >= _WAV_PLACEHOLDER_SIZE:
                return None
            return size / byte_rate
        else:
            f.seek(size + (size & 1), io.SEEK_CUR)


def _reason(error: av.FFmpegError) -> str:
    return error.strerror or type(error).__name__


def resample(samples: np.ndarray, rate: int, target_rate: int = DEFAULT_SAMPLE_RATE) -> np.ndarray:
    """Resample float mono samples with FFmpeg's resampler (the same one `decode_audio` uses)."""
    x = np.ascontiguousarray(samples, dtype=np.float32).reshape(-1)
    if rate == target_rate or len(x) == 0:
        return x.copy()
    resampler = av.AudioResampler(format="fltp", layout="mono", rate=target_rate)
    frame = av.AudioFrame.from_ndarray(x[None], format="fltp", layout="mono")
    frame.sample_rate = rate
    chunks: list[np.ndarray] = []
    for out in [*resampler.resample(frame), *resampler.resample(None)]:
        _append_mono(out, chunks)
    return np.concatenate(chunks) if chunks else np.zeros(0, np.float32)
