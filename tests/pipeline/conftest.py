"""The shipped models, loaded once for the pipeline tests."""

from __future__ import annotations

import subprocess

import pytest

from gesticulate.audio.decode import DecodedAudio, decode_audio
from gesticulate.pipeline import Synthesizer


@pytest.fixture(scope="session")
def synthesizer() -> Synthesizer:
    return Synthesizer.load(threads=2)


def espeak(text: str) -> DecodedAudio:
    wav = subprocess.run(["espeak-ng", "--stdout", "-v", "en-us", "-s", "150", text], capture_output=True, check=True).stdout
    return decode_audio(wav)


@pytest.fixture(scope="session")
def speech() -> DecodedAudio:
    return espeak("Hello everyone, thank you for coming. Let me count: one, two, three. I am very happy to see you.")
