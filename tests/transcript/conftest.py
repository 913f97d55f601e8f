"""The espeak-ng test speech, made once per session."""

from __future__ import annotations

import shutil

import pytest

from tests.transcript.speech import Speech, lay_out


@pytest.fixture(scope="session")
def speech() -> Speech:
    if shutil.which("espeak-ng") is None:
        pytest.skip("espeak-ng (Debian package) makes the test speech")
    return lay_out(["the weather is nice today", "i would like a cup of coffee", "please open the door"], [0.8, 0.8, 0.6])
