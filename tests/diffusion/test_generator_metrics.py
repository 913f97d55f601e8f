import numpy as np
import pytest

from gesticulate.evaluation.generator_metrics import (
    WRISTS,
    beat_align,
    diversity,
    energy_speed_correlation,
    format_report,
    frechet_distance,
    motion_beats,
    windows_of,
    wrist_acceleration,
    wrist_stats,
)


def test_frechet_distance_of_gaussians() -> None:
    rng = np.random.default_rng(0)
    a = rng.standard_normal((4000, 3))
    assert frechet_distance(a, a) == pytest.approx(0.0, abs=1e-6)
    assert frechet_distance(a, a + np.array([2.0, 0.0, 0.0])) == pytest.approx(4.0, abs=1e-6)
    # Same mean, variance 4 instead of 1 in each of 3 dimensions: 3 (1 + 4 - 2 * 2) = 3.
    assert frechet_distance(a, 2 * a) == pytest.approx(3.0, rel=0.05)


def test_diversity_scales_with_spread() -> None:
    rng = np.random.default_rng(1)
    x = rng.standard_normal((200, 8))
    assert diversity(3 * x) == pytest.approx(3 * diversity(x), rel=1e-9)
    assert diversity(np.zeros((50, 8))) == 0.0


def _hands_moving(speed_profile: np.ndarray) -> np.ndarray:
    """(T, 52, 3) positions: every joint still except the upper body moving along x with the given speed."""
    t = len(speed_profile)
    pos = np.zeros((t, 52, 3))
    x = np.cumsum(speed_profile) / 30.0
    for j in (5, 7, 8, 9, 26, 27, 28):
        pos[:, j, 0] = x
    return pos


def test_motion_beats_are_speed_minima_and_align_with_onsets() -> None:
    t = np.arange(300) / 30.0
    speed = 50 + 40 * np.cos(2 * np.pi * 1.0 * t)  # minima at 0.5, 1.5, ... s
    beats = motion_beats(_hands_moving(speed))
    assert np.allclose(beats, np.arange(0.5, 9.6, 1.0), atol=2 / 30)
    assert beat_align(beats, np.arange(0.5, 10, 1.0)) > 0.97
    assert beat_align(beats, np.arange(0.0, 10, 1.0)) < 0.5  # half a period off
    assert beat_align(np.array([]), np.array([1.0])) == 0.0


def test_energy_speed_correlation_sign() -> None:
    t = np.arange(300) / 30.0
    energy = np.sin(2 * np.pi * 0.5 * t)
    follow = _hands_moving(50 + 40 * energy)
    oppose = _hands_moving(50 - 40 * energy)
    assert energy_speed_correlation(energy, follow) > 0.9
    assert energy_speed_correlation(energy, oppose) < -0.9


def test_wrist_stats_and_windows() -> None:
    pos = np.zeros((60, 52, 3))
    pos[:, WRISTS[0], 0] = np.arange(60)  # 1 cm per frame
    speed, amp = wrist_stats(pos)
    assert speed == pytest.approx(15.0)  # (30 + 0) / 2 cm/s
    assert amp > 0
    assert windows_of(np.zeros((100, 4)), stride=10, length=60).shape == (5, 60, 4)
    assert windows_of(np.zeros((30, 4))).shape == (0, 60, 4)


def test_wrist_acceleration_of_a_parabola_and_of_jitter() -> None:
    # Wrists moving x = t^2 (cm, t in s): second difference * fps^2 = 2 cm/s^2 everywhere.
    fps = 30.0
    t = np.arange(60) / fps
    pos = np.zeros((60, 30, 3))
    pos[:, list(WRISTS), 0] = (t**2)[:, None]
    assert wrist_acceleration(pos, fps) == pytest.approx(2.0, rel=1e-6)
    jitter = pos.copy()
    jitter[::2, list(WRISTS), 1] += 0.5  # 0.5 cm alternating every frame
    assert wrist_acceleration(jitter, fps) > 100 * wrist_acceleration(pos, fps)


def test_report_prints_each_condition_with_its_standard_error() -> None:
    row = {"FGD_vs_train_speech": 1.0, "diversity": 2.0, "beat_align": 0.9231, "beat_align_se": 0.0015,
           "energy_speed_corr": 0.135, "energy_speed_corr_se": 0.012, "wrist_speed_cm_s": 40.0, "wrist_accel_cm_s2": 300.0}
    style = {"real_holdout_top1": 0.9, "generated_top1_mean_gamma0": 0.7, "generated_top1_mean_gamma-2": 0.9,
             "per_prompt": {"active": {"top1_gamma0": 0.7, "top1_gamma-2": 0.9}}}
    report = {"held_out_frames": 381, "seeds": 10, "speech_seeds": 60, "speech": {"model": row},
              "style_classifier": style, "style_wrists": {"excited": {"wrist_speed_cm_s": 41.0, "wrist_amplitude_cm": 12.0}}}
    text = format_report(report)
    assert "60 samples per condition" in text and "10 samples per prompt" in text
    assert "0.923 +- 0.002" in text and "0.135 +- 0.012" in text
