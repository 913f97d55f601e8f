import numpy as np
import pytest

from gesticulate.evaluation.generator_metrics import (
    FINGERS,
    HEAD,
    PER_SAMPLE,
    UPPER_BODY,
    WRISTS,
    acceleration_p99,
    beat_align,
    bootstrap_se,
    central_speed,
    diversity,
    energy_speed_correlation,
    finger_acceleration_p99,
    finger_speed,
    format_report,
    frechet_distance,
    head_speed,
    joint_beats,
    judge_targets,
    lagged_correlations,
    lagged_coupling,
    shuffled_speech,
    windows_of,
    wrist_acceleration,
    wrist_stats,
)

FPS = 30.0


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


def _upper_body_moving(speed_profile: np.ndarray) -> np.ndarray:
    """(T, 52, 3) positions: every joint still except the 13 upper-body joints moving along x with this speed."""
    pos = np.zeros((len(speed_profile), 52, 3))
    x = np.cumsum(speed_profile) / FPS
    for j in UPPER_BODY:
        pos[:, j, 0] = x
    return pos


def test_central_speed_of_uniform_motion() -> None:
    pos = np.zeros((10, 2, 3))
    pos[:, 1, 2] = 3.0 * np.arange(10)  # 3 cm per frame
    speed = central_speed(pos, FPS)
    assert speed.shape == (10, 2)
    assert np.allclose(speed[:, 1], 90.0) and np.allclose(speed[:, 0], 0.0)


def test_joint_beats_are_minima_of_a_moving_joint() -> None:
    t = np.arange(300) / FPS
    speed = 50 + 40 * np.cos(2 * np.pi * t)  # minima (10 cm/s) at 0.5, 1.5, ... s
    beats = joint_beats(speed, mean_speed=50.0)
    assert np.allclose(beats / FPS, np.arange(0.5, 9.6, 1.0), atol=1.5 / FPS)
    # Minima where the joint barely moves (speed / mean speed 0.2 here) are dropped above that threshold.
    assert len(joint_beats(speed, mean_speed=50.0, moving=0.25)) == 0
    # order 7: a wiggle faster than 7 frames on each side is not a beat of its own.
    wiggly = speed + 3 * np.cos(2 * np.pi * 5 * t)
    assert len(joint_beats(wiggly, 50.0)) == len(beats)


def test_beat_align_standard_way() -> None:
    # Speeds sampled half a frame early: the central differences of their sum are then slowest on a frame.
    t = (np.arange(360) - 0.5) / FPS  # 12 s
    pos = _upper_body_moving(50 + 40 * np.cos(2 * np.pi * t))  # every upper-body joint slowest at k + 0.5 s
    mean_speed = np.full(52, 50.0)
    on_beats = np.arange(0.5, 12, 1.0)
    assert beat_align(pos, on_beats, mean_speed) > 0.99
    half_off = np.arange(0.0, 12, 1.0)
    assert beat_align(pos, half_off, mean_speed) == pytest.approx(np.exp(-(0.5**2) / (2 * 0.3**2)), abs=0.02)
    # Only onsets inside [2 s, end - 2 s] count: far-off ones in the trimmed ends change nothing.
    assert beat_align(pos, np.concatenate([[0.2, 11.9], on_beats[2:-2]]), mean_speed) > 0.99
    # Joints that never move (here: all but the upper body's) would score 0; the 13 all move.
    still = np.zeros_like(pos)
    assert beat_align(still, on_beats, mean_speed) == 0.0
    assert beat_align(pos, np.array([]), mean_speed) == 0.0


def test_lagged_coupling_finds_a_lead_and_ignores_sign() -> None:
    rng = np.random.default_rng(0)
    energy = np.convolve(rng.standard_normal(600), np.ones(15) / 15, mode="same")
    lead = 6  # the motion runs 0.2 s ahead of the speech
    speed = np.concatenate([energy[lead:], np.full(lead, energy[-1])])
    follow = _upper_body_moving(200 + 300 * speed)  # speeds stay positive, so |velocity| is the profile
    oppose = _upper_body_moving(200 - 300 * speed)
    assert lagged_coupling([lagged_correlations(energy, follow)]) > 0.95
    assert lagged_coupling([lagged_correlations(energy, oppose)]) > 0.95
    assert abs(int(np.argmax(lagged_correlations(energy, follow))) - lead) <= 1  # speed by central differences
    # A motion that lags the speech is outside the 0-0.5 s of lead looked at.
    late = np.concatenate([np.full(20, energy[0]), energy[:-20]])
    assert lagged_coupling([lagged_correlations(energy, _upper_body_moving(200 + 300 * late))]) < 0.5
    noise = _upper_body_moving(200 + 20 * rng.standard_normal(600))
    assert lagged_coupling([lagged_correlations(energy, noise)]) < 0.3


def test_lagged_coupling_of_a_row_does_not_reward_spread() -> None:
    # Samples that each follow a different stand-in for the speech spread their r against the true speech
    # (a mean |r| of about 0.1-0.2); samples that all follow the true speech weakly (r about 0.2) agree.
    rng = np.random.default_rng(1)

    def loudness() -> np.ndarray:
        return np.convolve(rng.standard_normal(400), np.ones(15) / 15, mode="same")

    energy = loudness()
    weak = [lagged_correlations(energy, _upper_body_moving(200 + 60 * energy + 25 * rng.standard_normal(400)))
            for _ in range(40)]
    others = [lagged_correlations(energy, _upper_body_moving(200 + 300 * loudness())) for _ in range(40)]
    assert np.mean([np.abs(c).max() for c in others]) > 0.1  # per-sample |r|: the shuffled row would look coupled
    assert lagged_coupling(weak) > 0.15
    assert lagged_coupling(others) < 0.1
    assert lagged_coupling([]) == 0.0


def test_energy_speed_correlation_sign() -> None:
    t = np.arange(300) / FPS
    energy = np.sin(2 * np.pi * 0.5 * t)
    assert energy_speed_correlation(energy, _upper_body_moving(50 + 40 * energy)) > 0.9
    assert energy_speed_correlation(energy, _upper_body_moving(50 - 40 * energy)) < -0.9


def test_acceleration_p99_of_a_parabola_and_of_jitter() -> None:
    t = np.arange(60) / FPS
    pos = np.zeros((60, 52, 3))
    pos[:, list(WRISTS), 0] = (t**2)[:, None]  # x = t^2 cm: acceleration 2 cm/s^2 everywhere
    assert acceleration_p99(pos, WRISTS) == pytest.approx(2.0, rel=1e-6)
    assert wrist_acceleration(pos, FPS) == pytest.approx(2.0, rel=1e-6)
    jitter = pos.copy()
    jitter[::7, WRISTS[0], 1] += 0.5  # a 0.5 cm spike every 7 frames: rare, so the p99 sees it, not the median
    assert acceleration_p99(jitter, WRISTS) > 100 * acceleration_p99(pos, WRISTS)


def test_finger_figures_are_relative_to_their_hand() -> None:
    t = np.arange(90) / FPS
    pos = np.zeros((90, 52, 3))
    pos[:, :, 0] = 30 * np.sin(2 * np.pi * t)[:, None]  # the whole body swings together
    assert finger_speed(pos) == pytest.approx(0.0, abs=1e-9)
    assert finger_acceleration_p99(pos) == pytest.approx(0.0, abs=1e-6)
    assert head_speed(pos) == pytest.approx(0.0, abs=1e-9)  # the head moves with the hips
    curl = pos.copy()
    fingers = FINGERS[0][1]
    curl[:, list(fingers), 1] += 2.0 * np.arange(90)[:, None]  # one hand's fingers 2 cm per frame
    assert finger_speed(curl) == pytest.approx(0.5 * 60.0)  # 60 cm/s on one hand of two
    nod = pos.copy()
    nod[:, HEAD, 2] += np.arange(90)  # 1 cm per frame
    assert head_speed(nod) == pytest.approx(30.0)


def test_shuffled_speech_moves_each_onset_with_its_block() -> None:
    rng = np.random.default_rng(3)
    energy = np.repeat(np.arange(10.0), 30)[:290]  # block k holds the value k; the last block is short
    onsets = np.array([0.5, 3.2, 7.0, 9.5])
    shuffled, moved = shuffled_speech(energy, onsets, 30, rng)
    assert sorted(shuffled.tolist()) == sorted(energy.tolist())
    # Each onset lands where its block went: the energy under it is the same as before.
    before = sorted(energy[np.floor(onsets * FPS).astype(int)].tolist())
    after = sorted(shuffled[np.floor(moved * FPS + 1e-9).astype(int)].tolist())
    assert before == after and len(moved) == len(onsets)


def test_bootstrap_se_of_a_mean() -> None:
    rng = np.random.default_rng(0)
    groups = [rng.standard_normal((1, 1)) for _ in range(100)]
    se = bootstrap_se(lambda g: float(np.concatenate(g).mean()), groups, reps=400)
    assert se == pytest.approx(float(np.std(np.concatenate(groups), ddof=1) / 10), rel=0.25)
    assert bootstrap_se(lambda g: 0.0, groups[:1]) == 0.0


def test_wrist_stats_and_windows() -> None:
    pos = np.zeros((60, 52, 3))
    pos[:, WRISTS[0], 0] = np.arange(60)  # 1 cm per frame
    speed, amp = wrist_stats(pos)
    assert speed == pytest.approx(15.0)  # (30 + 0) / 2 cm/s
    assert amp > 0
    assert windows_of(np.zeros((100, 4)), stride=10, length=60).shape == (5, 60, 4)
    assert windows_of(np.zeros((30, 4))).shape == (0, 60, 4)


def _row(**over: float) -> dict[str, float]:
    base = {"FGD": 300.0, "diversity": 40.0, "n": 60.0, "wrist_acc_p99": 1000.0, "finger_acc_p99": 500.0,
            "wrist_speed_cm_s": 40.0, "wrist_amplitude_cm": 12.0, "head_speed_cm_s": 8.0, "finger_speed_cm_s": 10.0,
            "beat_align": 0.5, "lagged_coupling": 0.2, "energy_speed_corr": 0.0, "wrist_accel_mean_cm_s2": 300.0}
    base.update(over)
    for key in ("FGD", "diversity", "lagged_coupling", *PER_SAMPLE):
        base.setdefault(f"{key}_se", 0.0)
    base.update({k: v for k, v in over.items() if k.endswith("_se")})
    return base


def _report() -> dict:
    style = {"real_holdout_top1": 0.9, "generated_top1_speech_gamma0_mean": 0.82, "generated_top1_gamma0_mean": 0.7,
             "generated_top1_gamma-2_mean": 0.9,
             "per_prompt": {"active": {"top1_speech_gamma0": 0.9, "top1_gamma0": 0.7, "top1_gamma-2": 0.9},
                            "normal": {"top1_speech_gamma0": 0.55, "top1_gamma0": 0.3, "top1_gamma-2": 0.5}}}
    wrists = {f"{p} +speech": {"wrist_speed_cm_s": v, "wrist_amplitude_cm": v / 4}
              for p, v in (("excited", 44.0), ("active", 43.0), ("tired", 40.0), ("sad", 39.0))}
    speech = {
        "capture": _row(),
        # Smoother than 1.3x on the wrists, jittery fingers (2x), FGD 2.5x, wrists 30 % fast.
        "model": _row(FGD=750.0, diversity=33.0, wrist_acc_p99=1250.0, finger_acc_p99=1000.0, wrist_speed_cm_s=52.0,
                      head_speed_cm_s=9.0, finger_speed_cm_s=2.0, beat_align=0.53, beat_align_se=0.005,
                      lagged_coupling=0.25, lagged_coupling_se=0.01),
        "model_shuffled_audio": _row(beat_align=0.51, beat_align_se=0.005, lagged_coupling=0.20, lagged_coupling_se=0.01),
        "model_without_audio": _row(beat_align=0.525, beat_align_se=0.005, lagged_coupling=0.21, lagged_coupling_se=0.01),
        "random_real_clips": _row(),
    }
    return {"model": "m", "steps": 14, "held_out_frames": 381, "seeds": 10, "speech_seeds": 60, "speech": speech,
            "capture_null": {}, "style_classifier": style, "style_wrists": wrists}


def test_each_target_is_judged_from_the_rows() -> None:
    verdict = {t["target"]: t["passed"] for t in judge_targets(_report())}
    assert verdict["wrist acceleration p99 <= 1.3x capture's"] is True
    assert verdict["finger acceleration p99 <= 1.5x capture's"] is False
    assert verdict["FGD <= 2x capture's"] is False
    assert verdict["diversity >= 0.8x capture's"] is True  # 33 / 40 = 0.825
    assert verdict["wrist speed within 25 % of capture's"] is False
    assert verdict["head speed within 30 %"] is True
    assert verdict["finger speed within 30 %"] is False  # nearly frozen
    # 0.53 vs 0.51, SE of the difference 0.0071: +2.8 SE, short of 3; vs no audio +0.7 SE.
    assert verdict["BeatAlign: model beats shuffled audio by >= 3 SE"] is False
    assert verdict["BeatAlign: model beats no audio by >= 3 SE"] is False
    assert verdict["lagged coupling: model beats shuffled audio by >= 3 SE"] is True  # 0.05 / 0.0141 = 3.5 SE
    assert verdict["lagged coupling: model beats no audio by >= 3 SE"] is False
    assert verdict["style top-1 mean >= 0.80 (gamma 0, with speech)"] is True
    assert verdict["style top-1 of each style >= 0.60"] is False
    assert verdict["excited/active faster and wider than tired/sad (with speech)"] is True


def test_report_prints_rows_with_standard_errors_and_a_verdict_per_target() -> None:
    report = _report()
    report["targets"] = judge_targets(report)
    text = format_report(report)
    assert "60 samples per condition" in text and "10 samples per prompt" in text
    assert "0.5300 +- 0.0050" in text
    for name in ("capture", "model_shuffled_audio", "model_without_audio", "random_real_clips"):
        assert name in text
    assert "PASS  wrist acceleration p99" in text and "FAIL  FGD <= 2x capture's" in text
    assert f"{sum(t['passed'] for t in report['targets'])} of {len(report['targets'])} pass" in text
