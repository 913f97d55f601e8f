"""Time-series helpers: nearest marked frame, Gaussian smoothing, residual fades, moving average."""

import numpy as np

from gesticulate.motion.filters import carry_residual, moving_average, nearest_marked, smooth_in_time


def test_nearest_marked_picks_the_closer_side() -> None:
    mask = np.zeros(10, bool)
    mask[[2, 7]] = True
    np.testing.assert_array_equal(nearest_marked(mask), [2, 2, 2, 2, 2, 7, 7, 7, 7, 7])


def test_carry_residual_fades_linearly_from_the_nearest_marked_frame() -> None:
    residual = np.zeros((1, 20, 1))
    residual[0, 5] = 1.0
    mask = np.zeros((1, 20), bool)
    mask[0, 5] = True
    out = carry_residual(residual, mask, 4)[0, :, 0]
    np.testing.assert_allclose(out[5:10], [1.0, 0.75, 0.5, 0.25, 0.0])
    np.testing.assert_allclose(out[1:6], [0.0, 0.25, 0.5, 0.75, 1.0])
    assert not carry_residual(residual, np.zeros((1, 20), bool), 4).any()


def test_smoothing_removes_frame_to_frame_noise_and_keeps_slow_motion() -> None:
    rng = np.random.default_rng(0)
    t = np.arange(120) / 30.0
    slow = np.sin(2 * np.pi * 1.0 * t)[None, :, None]  # a 1 Hz gesture
    noise = 0.1 * rng.standard_normal((1, 120, 1))
    out = smooth_in_time(slow + noise, 2.0)
    assert np.abs(np.diff(out - slow, axis=1)).mean() < 0.25 * np.abs(np.diff(noise, axis=1)).mean()
    assert np.abs(out - slow)[:, 10:-10].max() < 0.2  # the gesture itself kept (1 Hz loses ~8 %)
    np.testing.assert_array_equal(smooth_in_time(slow, 0.0), slow)
    np.testing.assert_allclose(smooth_in_time(np.ones((2, 30, 3)), 2.0), 1.0)


def test_moving_average_is_the_centred_mean_with_edges_held() -> None:
    x = np.random.default_rng(0).standard_normal((50, 3))
    out = moving_average(x, 5)
    np.testing.assert_allclose(out[10], x[8:13].mean(axis=0))
    np.testing.assert_allclose(out[0], (3 * x[0] + x[1] + x[2]) / 5)
    assert out.shape == x.shape
