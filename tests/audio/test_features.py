import numpy as np
import pytest

from gesticulate.audio.features import FEATURE_DIM, N_MELS, audio_features, energy, n_frames_for, normalize

SR = 16000


def _tone(seconds: float, hz: float, amp: float = 0.3) -> np.ndarray:
    t = np.arange(int(seconds * SR)) / SR
    return (amp * np.sin(2 * np.pi * hz * t)).astype(np.float32)


def test_shape_follows_duration_and_frame_rate() -> None:
    f = audio_features(_tone(2.0, 200))
    assert f.shape == (60, FEATURE_DIM) == (n_frames_for(2 * SR), 44)
    assert audio_features(_tone(2.0, 200), n_frames=75).shape == (75, FEATURE_DIM)


def test_pitch_voicing_and_energy() -> None:
    y = np.concatenate([_tone(1.0, 220), np.zeros(SR, np.float32)])
    f = audio_features(y)
    log_f0, voiced = f[:, N_MELS], f[:, N_MELS + 1]
    assert np.median(log_f0[5:25]) == pytest.approx(np.log2(220 / 55), abs=0.05)
    assert voiced[5:25].mean() > 0.9 and voiced[40:55].mean() < 0.1
    e = energy(f)
    assert e[5:25].mean() > e[40:55].mean() + 3


def test_onsets_peak_at_clicks() -> None:
    y = np.zeros(3 * SR, np.float32)
    clicks = [0.5, 1.5, 2.5]
    for c in clicks:
        i = int(c * SR)
        y[i : i + 800] = _tone(0.05, 1000, 0.8)
    onset = audio_features(y)[:, N_MELS + 3]
    for c in clicks:
        frame = round(c * 30)
        assert onset[frame - 1 : frame + 3].max() > 3 * np.median(onset) + 1e-3


def test_wrong_rate_is_refused() -> None:
    with pytest.raises(ValueError):
        audio_features(np.zeros(1000), sr=8000)


def test_normalize_standardises_all_but_the_voicing_flag() -> None:
    rng = np.random.default_rng(0)
    f = rng.standard_normal((100, FEATURE_DIM)) * 3 + 1
    f[:, N_MELS + 1] = rng.integers(0, 2, 100)
    z = normalize(f)
    cols = [c for c in range(FEATURE_DIM) if c != N_MELS + 1]
    np.testing.assert_allclose(z[:, cols].mean(0), 0, atol=1e-5)
    np.testing.assert_array_equal(z[:, N_MELS + 1], f[:, N_MELS + 1])


def test_long_audio_is_analysed_in_pieces_that_join_without_a_trace(monkeypatch) -> None:
    from gesticulate.audio import features

    rng = np.random.default_rng(0)
    t = np.arange(16000 * 70) / 16000
    wave = (0.3 * np.sin(2 * np.pi * 180 * t * (1 + 0.1 * np.sin(t))) * (np.sin(2 * np.pi * 0.7 * t) > 0)
            + 0.01 * rng.standard_normal(len(t))).astype(np.float32)
    pieces = features.audio_features(wave, 16000)
    monkeypatch.setattr(features, "CHUNK_S", 1e9)
    whole = features.audio_features(wave, 16000)
    assert pieces.shape == whole.shape == (70 * 30, features.FEATURE_DIM)
    # Log-mel and energy are local: identical. Voicing and onsets take a per-piece reference level.
    np.testing.assert_allclose(pieces[:, : features.N_MELS], whole[:, : features.N_MELS], atol=1e-4)
    np.testing.assert_allclose(pieces[:, features.N_MELS + 2], whole[:, features.N_MELS + 2], atol=1e-4)
    assert np.corrcoef(pieces[:, -1], whole[:, -1])[0, 1] > 0.95
