import numpy as np

from gesticulate.pipeline.pauses import rest_weights, settle_pauses, settling


def test_rest_weights_rise_with_the_distance_to_speech() -> None:
    speaking = np.zeros(100, bool)
    speaking[40:50] = True
    w = rest_weights(speaking, fps=10.0, settle_s=1.0)
    assert (w[40:50] == 0).all()
    np.testing.assert_allclose(w[[55, 60, 35, 30]], [0.6, 1.0, 0.5, 1.0])
    assert (rest_weights(np.zeros(5, bool), 30.0) == 1).all()


def test_pauses_settle_and_speech_and_units_are_untouched() -> None:
    rng = np.random.default_rng(1)
    x = rng.standard_normal((300, 4)).astype(np.float32)
    speaking = np.zeros(300, bool)
    speaking[100:150] = True
    fixed = np.zeros(300, bool)
    fixed[250:260] = True
    out = settle_pauses(x, speaking, fixed, 30.0)
    np.testing.assert_array_equal(out[100:150], x[100:150])
    np.testing.assert_array_equal(out[250:260], x[250:260])
    # Far from speech only the slow drift is left: frame-to-frame change falls by far.
    assert np.abs(np.diff(out[180:240], axis=0)).mean() < 0.1 * np.abs(np.diff(x[180:240], axis=0)).mean()


def test_settling_names_the_frames_settle_pauses_changes() -> None:
    rng = np.random.default_rng(2)
    x = rng.standard_normal((400, 3)).astype(np.float32)
    speaking = np.zeros(400, bool)
    speaking[50:120] = speaking[200:330] = True
    fixed = np.zeros(400, bool)
    fixed[20:40] = True
    changed = np.any(settle_pauses(x, speaking, fixed, 30.0) != x, axis=1)
    np.testing.assert_array_equal(changed, settling(speaking, fixed, 30.0))
