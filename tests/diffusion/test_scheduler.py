import numpy as np
import pytest

from gesticulate.diffusion.scheduler import DDIMScheduler, cosine_betas, linear_betas


@pytest.mark.parametrize("schedule", ["cosine", "linear"])
def test_alpha_bar_falls_from_one_to_nearly_zero(schedule: str) -> None:
    s = DDIMScheduler(1000, schedule)
    ab = s.alphas_cumprod
    assert np.all(np.diff(ab) < 0)
    assert ab[0] > 0.99 and ab[-1] < 1e-3


def test_betas_are_valid() -> None:
    for betas in (cosine_betas(500), linear_betas(500)):
        assert np.all(betas > 0) and np.all(betas < 1)


def test_unknown_schedule_is_refused() -> None:
    with pytest.raises(ValueError):
        DDIMScheduler(100, "quadratic")


def test_set_timesteps_spans_noisiest_to_clean() -> None:
    s = DDIMScheduler(1000)
    s.set_timesteps(10)
    ts = s.timesteps
    assert len(ts) == 10 and ts[0] == 999 and ts[-1] == 0
    assert np.all(np.diff(ts) < 0)
    assert s.previous(0) == -1 and s.previous(999) == ts[1]
    with pytest.raises(ValueError):
        s.set_timesteps(0)


def test_ddim_with_a_perfect_prediction_recovers_the_sample() -> None:
    rng = np.random.default_rng(0)
    x0 = rng.standard_normal((20, 5))
    s = DDIMScheduler(1000)
    s.set_timesteps(12)
    x = s.add_noise(x0, rng.standard_normal(x0.shape), int(s.timesteps[0]))
    for t in s.timesteps:
        x = s.step(x0, int(t), x)
    np.testing.assert_allclose(x, x0, atol=1e-9)


def test_ddim_step_keeps_the_implied_noise() -> None:
    # With eta = 0 the step moves along the same noise direction: x_prev = add_noise(x0, eps, t_prev).
    rng = np.random.default_rng(1)
    x0, eps = rng.standard_normal((8, 3)), rng.standard_normal((8, 3))
    s = DDIMScheduler(1000)
    s.set_timesteps(5)
    t = int(s.timesteps[1])
    x_prev = s.step(x0, t, s.add_noise(x0, eps, t))
    np.testing.assert_allclose(x_prev, s.add_noise(x0, eps, s.previous(t)), atol=1e-9)


def test_eta_adds_noise_and_needs_a_generator() -> None:
    s = DDIMScheduler(1000, eta=1.0)
    s.set_timesteps(4)
    x = np.zeros((4, 2))
    with pytest.raises(ValueError):
        s.step(x, int(s.timesteps[0]), x)
    a = s.step(x, int(s.timesteps[0]), x, np.random.default_rng(0))
    assert np.abs(a).max() > 0


def test_add_noise_has_the_forward_variance() -> None:
    s = DDIMScheduler(1000)
    rng = np.random.default_rng(2)
    x = s.add_noise(np.zeros(200_000), rng.standard_normal(200_000), 500)
    assert abs(x.var() - (1 - s.alphas_cumprod[500])) < 0.01


def test_inpaint_fixes_known_frames_and_leaves_the_rest() -> None:
    s = DDIMScheduler(1000)
    rng = np.random.default_rng(3)
    x = rng.standard_normal((10, 4))
    known = np.full((10, 4), 5.0)
    mask = np.zeros((10, 1))
    mask[:3] = 1
    clean = s.inpaint(x, known, mask, -1, rng)
    np.testing.assert_array_equal(clean[:3], known[:3])
    np.testing.assert_array_equal(clean[3:], x[3:])
    noisy = s.inpaint(x, known, mask, 999, rng)
    assert np.abs(noisy[:3] - 5.0).mean() > 1.0  # re-noised to the step's level, not left clean
