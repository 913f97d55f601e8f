"""decode_audio: every upload format, encoded here by PyAV itself, and the errors a user can cause."""

from __future__ import annotations

import io
import shutil
import subprocess
from fractions import Fraction
from pathlib import Path

import av
import numpy as np
import pytest

from gesticulate.audio.decode import AudioDecodeError, DecodedAudio, decode_audio, resample

FRAME_S = 1 / 30  # one motion frame: the timing precision the gestures need


class Unseekable(io.RawIOBase):
    """A write-only stream: the muxer cannot go back to fill in the duration, as with MediaRecorder's chunks."""

    def __init__(self) -> None:
        self.data = bytearray()

    def writable(self) -> bool:
        return True

    def write(self, b: bytes | bytearray | memoryview) -> int:  # type: ignore[override]
        self.data += bytes(b)
        return len(b)


def encode(
    samples: np.ndarray, rate: int, container: str, codec: str, sample_format: str | None = None, streamed: bool = False
) -> bytes:
    """Encode (channels, n) float samples in [-1, 1] with PyAV, as a browser or a phone would hand them to us."""
    channels = samples.shape[0]
    buf: io.BytesIO | Unseekable = Unseekable() if streamed else io.BytesIO()
    with av.open(buf, "w", format=container) as out:
        stream = out.add_stream(codec, rate=rate)
        stream.layout = "mono" if channels == 1 else "stereo"
        fmt = av.AudioFormat(sample_format or stream.codec_context.codec.audio_formats[0].name)
        stream.format = fmt
        step = 1024
        for start in range(0, samples.shape[1], step):
            block = samples[:, start : start + step]
            data = block if fmt.is_planar else block.T.reshape(1, -1)
            if fmt.name.startswith("s16"):
                data = np.round(data * 32767).astype(np.int16)
            elif fmt.name.startswith("s32"):
                data = np.round(data * 2147483647.0).astype(np.int32)
            elif fmt.name == "u8":
                data = np.round(data * 127 + 128).astype(np.uint8)
            else:
                data = data.astype(np.float32)
            frame = av.AudioFrame.from_ndarray(np.ascontiguousarray(data), format=fmt.name, layout=stream.layout.name)
            frame.sample_rate = rate
            frame.pts = start
            frame.time_base = Fraction(1, rate)
            for packet in stream.encode(frame):
                out.mux(packet)
        for packet in stream.encode(None):
            out.mux(packet)
    return bytes(buf.data) if isinstance(buf, Unseekable) else buf.getvalue()


def sine(rate: int, seconds: float, freq: float = 440.0, amplitude: float = 0.5, channels: int = 1) -> np.ndarray:
    t = np.arange(round(rate * seconds)) / rate
    return np.repeat((amplitude * np.sin(2 * np.pi * freq * t))[None], channels, 0).astype(np.float32)


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x, dtype=np.float64))))


def dominant_hz(audio: DecodedAudio) -> float:
    spectrum = np.abs(np.fft.rfft(audio.samples * np.hanning(len(audio.samples))))
    return float(np.fft.rfftfreq(len(audio.samples), 1 / audio.sample_rate)[np.argmax(spectrum)])


# container, codec, sample format (None: the encoder's first), what FFmpeg reports back, lossy
FORMATS = [
    ("wav", "pcm_s16le", None, ("wav", "pcm_s16le"), False),
    ("wav", "pcm_u8", None, ("wav", "pcm_u8"), False),
    ("wav", "pcm_s24le", None, ("wav", "pcm_s24le"), False),
    ("wav", "pcm_f32le", None, ("wav", "pcm_f32le"), False),
    ("flac", "flac", None, ("flac", "flac"), False),
    ("mp3", "libmp3lame", "fltp", ("mp3", "mp3float"), True),
    ("ogg", "libopus", None, ("ogg", "opus"), True),
    ("webm", "libopus", None, ("matroska,webm", "opus"), True),  # what MediaRecorder makes in Chrome/Firefox
    ("ipod", "aac", None, ("mov,mp4,m4a,3gp,3g2,mj2", "aac"), True),  # .m4a, what Safari/iOS record
]


@pytest.mark.parametrize(("container", "codec", "sample_format", "reported", "lossy"), FORMATS, ids=[f[1] for f in FORMATS])
def test_each_format_keeps_duration_level_and_pitch(
    container: str, codec: str, sample_format: str | None, reported: tuple[str, str], lossy: bool
) -> None:
    seconds, source = 1.5, sine(48000, 1.5)
    audio = decode_audio(encode(source, 48000, container, codec, sample_format))
    assert (audio.container, audio.codec) == reported
    assert audio.sample_rate == 16000 and audio.samples.dtype == np.float32 and audio.samples.ndim == 1
    assert (audio.source_sample_rate, audio.source_channels) == (48000, 1)
    assert abs(audio.duration - seconds) <= FRAME_S
    # Inner part only: codec priming and the resampler's edges are not the level.
    inner = audio.samples[1600:-1600]
    level_db = 20 * np.log10(rms(inner) / rms(source))
    assert abs(level_db) < (1.0 if lossy else 0.1)  # 8-bit PCM: 127 vs 128 full scale is -0.07 dB
    assert abs(dominant_hz(audio) - 440) < 2


def test_streamed_webm_without_a_duration() -> None:
    data = encode(sine(48000, 2.0), 48000, "webm", "libopus", streamed=True)
    with av.open(io.BytesIO(data)) as probe:
        assert probe.duration is None  # nothing to check truncation against: it decodes what is there
    assert abs(decode_audio(data).duration - 2.0) <= FRAME_S
    assert decode_audio(data[: len(data) // 2]).duration < 1.5


@pytest.mark.parametrize("rate", [8000, 22050, 44100, 48000])
def test_any_rate_is_resampled_to_16k(rate: int) -> None:
    audio = decode_audio(encode(sine(rate, 1.0, freq=1000), rate, "wav", "pcm_s16le"))
    assert audio.source_sample_rate == rate and audio.sample_rate == 16000
    assert abs(audio.duration - 1.0) <= FRAME_S
    assert abs(dominant_hz(audio) - 1000) < 2
    assert abs(rms(audio.samples[800:-800]) - 0.5 / np.sqrt(2)) < 0.01


def test_other_target_rate() -> None:
    audio = decode_audio(encode(sine(16000, 1.0), 16000, "wav", "pcm_s16le"), sample_rate=8000)
    assert audio.sample_rate == 8000 and len(audio.samples) == pytest.approx(8000, abs=2)


def test_stereo_is_the_mean_of_its_channels() -> None:
    left, right = sine(16000, 1.0, 440, 0.4)[0], sine(16000, 1.0, 660, 0.2)[0]
    audio = decode_audio(encode(np.stack([left, right]), 16000, "wav", "pcm_s16le"))
    assert audio.source_channels == 2
    np.testing.assert_allclose(audio.samples, (left + right) / 2, atol=2e-4)
    # The same signal on both channels keeps its level (no -3 dB pan law).
    same = decode_audio(encode(sine(48000, 1.0, channels=2), 48000, "webm", "libopus"))
    assert abs(20 * np.log10(rms(same.samples[1600:-1600]) / rms(sine(48000, 1.0)))) < 1.0


def test_bytes_and_path_give_the_same_samples(tmp_path: Path) -> None:
    data = encode(sine(44100, 0.5), 44100, "mp3", "libmp3lame", "fltp")
    path = tmp_path / "a.mp3"
    path.write_bytes(data)
    np.testing.assert_array_equal(decode_audio(data).samples, decode_audio(path).samples)


@pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng (Debian package) makes the test speech")
def test_speech_through_browser_codecs_keeps_its_envelope() -> None:
    wav = subprocess.run(
        ["espeak-ng", "--stdout", "-s", "160", "the quick brown fox jumps over the lazy dog"], capture_output=True, check=True
    ).stdout
    reference = decode_audio(wav)  # espeak-ng writes a placeholder data size: must not read as truncated
    assert 1.5 < reference.duration < 5
    upsampled = decode_audio(wav, sample_rate=48000).samples[None]
    hop = 160  # 10 ms energy envelope

    def envelope(x: np.ndarray) -> np.ndarray:
        n = len(x) // hop
        return np.sqrt(np.mean(x[: n * hop].reshape(n, hop) ** 2, axis=1))

    for container, codec in [("webm", "libopus"), ("ipod", "aac"), ("mp3", "libmp3lame")]:
        audio = decode_audio(encode(upsampled, 48000, container, codec, "fltp" if codec == "libmp3lame" else None))
        assert abs(audio.duration - reference.duration) <= FRAME_S, container
        n = min(len(audio.samples), len(reference.samples))
        assert abs(20 * np.log10(rms(audio.samples[:n]) / rms(reference.samples[:n]))) < 1.0, container
        a, b = envelope(audio.samples[:n]), envelope(reference.samples[:n])
        assert np.corrcoef(a, b)[0, 1] > 0.95, container


def test_resample_keeps_pitch_and_level() -> None:
    x = sine(48000, 1.0, freq=440)[0]
    y = resample(x, 48000, 16000)
    assert y.dtype == np.float32 and abs(len(y) - 16000) <= 2
    audio = DecodedAudio(y, 16000, "", "", 48000, 1)
    assert abs(dominant_hz(audio) - 440) < 2 and abs(rms(y[800:-800]) - rms(x)) < 0.005
    np.testing.assert_array_equal(resample(x, 48000, 48000), x)


# --- errors a user can cause ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"", "empty"),
        (b"this is a plain text file, not audio at all\n" * 20, "not a recognised audio file"),
        (np.random.default_rng(0).integers(0, 256, 20000, dtype=np.uint8).tobytes(), "not a recognised audio file"),
    ],
    ids=["empty", "text", "random-bytes"],
)
def test_not_audio(data: bytes, message: str) -> None:
    with pytest.raises(AudioDecodeError, match=message):
        decode_audio(data)


def test_empty_file_path(tmp_path: Path) -> None:
    (tmp_path / "empty.wav").write_bytes(b"")
    with pytest.raises(AudioDecodeError, match="empty"):
        decode_audio(tmp_path / "empty.wav")


def test_video_without_audio() -> None:
    buf = io.BytesIO()
    with av.open(buf, "w", format="matroska") as out:
        stream = out.add_stream("mpeg4", rate=10)
        stream.width, stream.height, stream.pix_fmt = 32, 32, "yuv420p"
        for i in range(3):
            frame = av.VideoFrame.from_ndarray(np.full((32, 32, 3), 40 * i, np.uint8), format="rgb24")
            for packet in stream.encode(frame):
                out.mux(packet)
        for packet in stream.encode(None):
            out.mux(packet)
    with pytest.raises(AudioDecodeError, match="no audio stream"):
        decode_audio(buf.getvalue())


def test_too_short() -> None:
    with pytest.raises(AudioDecodeError, match="too short"):
        decode_audio(encode(sine(16000, 0.05), 16000, "wav", "pcm_s16le"))
    assert decode_audio(encode(sine(16000, 0.2), 16000, "wav", "pcm_s16le")).duration == pytest.approx(0.2)


TRUNCATABLE = [("wav", "pcm_s16le"), ("mp3", "libmp3lame"), ("ipod", "aac"), ("webm", "libopus")]


@pytest.mark.parametrize(("container", "codec"), TRUNCATABLE)
def test_truncated(container: str, codec: str) -> None:
    data = encode(sine(48000, 3.0), 48000, container, codec, "fltp" if codec == "libmp3lame" else None)
    with pytest.raises(AudioDecodeError, match="truncated"):
        decode_audio(data[: len(data) // 2])


def test_corrupt_data() -> None:
    data = bytearray(encode(sine(48000, 3.0), 48000, "mp3", "libmp3lame", "fltp"))
    at = len(data) // 3
    data[at : at + 2000] = np.random.default_rng(0).integers(0, 256, 2000, dtype=np.uint8).tobytes()
    with pytest.raises(AudioDecodeError, match="corrupt"):
        decode_audio(bytes(data))


def test_max_seconds_is_checked_while_decoding() -> None:
    data = encode(sine(48000, 3.0), 48000, "mp3", "libmp3lame", "fltp")
    with pytest.raises(AudioDecodeError, match="longer than the allowed 1 s"):
        decode_audio(data, max_seconds=1.0)
    assert decode_audio(data, max_seconds=3.0).duration == pytest.approx(3.0, abs=FRAME_S)
    # Corrupt the last third: a limit of 0.5 s must stop before reaching it (the error is the length, not the damage).
    broken = bytearray(data)
    at = 2 * len(broken) // 3
    broken[at : at + 2000] = np.random.default_rng(0).integers(0, 256, 2000, dtype=np.uint8).tobytes()
    with pytest.raises(AudioDecodeError, match="corrupt"):
        decode_audio(bytes(broken))
    with pytest.raises(AudioDecodeError, match=r"longer than the allowed 0\.5 s"):
        decode_audio(bytes(broken), max_seconds=0.5)


def test_rate_change_midway() -> None:
    # Two MP3 files glued together, 44.1 then 22.05 kHz: one stream whose frames change rate.
    first = encode(sine(44100, 1.0), 44100, "mp3", "libmp3lame", "fltp")
    with pytest.raises(AudioDecodeError, match="midway"):
        decode_audio(first + encode(sine(22050, 1.0), 22050, "mp3", "libmp3lame", "fltp"))


def test_error_is_a_value_error() -> None:
    assert issubclass(AudioDecodeError, ValueError)
