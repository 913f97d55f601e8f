import wave

import pytest

from gesticulate.library.speech import VOICES, espeak_available, fit_rate

pytestmark = pytest.mark.skipif(not espeak_available(), reason="espeak-ng is not installed")


@pytest.mark.parametrize(("text", "target"), [
    ("There is only one thing I need.", 3.1),
    ("Thank you for your help, my friend.", 1.4),
    ("Hello, hello, welcome!", 9.0),
])
def test_rate_is_tuned_to_the_motion_length(tmp_path, text, target):
    for voice in VOICES[:3]:
        path = tmp_path / "s.wav"
        s = fit_rate(text, voice, target, path)
        with wave.open(str(path), "rb") as w:
            seconds = w.getnframes() / w.getframerate()
        assert abs(seconds - s.seconds) < 1e-3  # the file on disk is the one reported
        assert abs(seconds - target) <= 0.1 * target
        assert 80 <= s.rate <= 450


def test_long_motions_get_pauses_between_words(tmp_path):
    s = fit_rate("That is really bad.", VOICES[0], 7.0, tmp_path / "s.wav")
    assert s.rate == 80 and s.gap > 0
