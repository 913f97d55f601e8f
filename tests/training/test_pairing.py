
import numpy as np
import pytest

from gesticulate.audio.features import FEATURE_DIM
from gesticulate.diffusion.config import GeneratorConfig
from gesticulate.diffusion.representation import Normalizer
from gesticulate.library.speech import espeak_available
from gesticulate.training.data import Clip
from gesticulate.training.pairing import (
    ENERGY,
    ONSET,
    PairedSpeech,
    PairingConfig,
    library_sentences,
    motion_clock,
    pick_weights,
    recorded_pool,
    synthetic_pool,
    warp_motion,
)
from gesticulate.training.windows import WindowSampler


def _features(loudness: np.ndarray, onsets: tuple[int, ...] = ()) -> np.ndarray:
    f = np.zeros((len(loudness), FEATURE_DIM))
    f[:, ENERGY] = loudness
    for i in onsets:
        f[i, ONSET] = 5.0
    return f


def test_clock_is_slow_in_pauses_fast_in_speech_and_dips_at_onsets() -> None:
    loud = np.r_[np.full(60, -9.0), np.full(60, -2.0), np.full(60, -9.0)]
    cfg = PairingConfig()
    clock = motion_clock(_features(loud), cfg)
    assert clock.mean() == pytest.approx(1.0)
    assert clock[80:100].mean() > 2.5 * clock[10:40].mean()  # 1 vs silent_rate 0.3 before the mean is made 1
    dipped = motion_clock(_features(loud, onsets=(90,)), cfg)
    assert dipped[90] < 0.6 * dipped[84] and dipped[90] < 0.6 * dipped[96]
    # The clock does not depend on the features' scale: raw and normalised speech give the same one.
    np.testing.assert_allclose(motion_clock(3.0 * _features(loud, (90,)) + 1.0, cfg), dipped, atol=1e-9)


def test_warp_reads_the_motion_at_the_clock_and_scales_root_steps() -> None:
    frames = np.arange(50, dtype=np.float64)
    motion = np.stack([np.full(50, 0.02), np.full(50, -0.01), frames, 2 * frames], axis=1)
    clock = np.r_[np.full(10, 0.5), np.full(10, 2.0)]
    out = warp_motion(motion, clock, start=3.0)
    expected_time = 3.0 + np.r_[0.0, np.cumsum(clock[:-1])]
    np.testing.assert_allclose(out[:, 2], expected_time, atol=1e-5)
    np.testing.assert_allclose(out[:, 3], 2 * expected_time, atol=1e-4)
    np.testing.assert_allclose(out[:, 0], 0.02 * clock, atol=1e-7)  # half the step at half speed
    held = warp_motion(motion, np.full(30, 3.0), start=0.0)  # runs past the end: the last pose is held
    assert held[-1, 2] == 49.0 and held.shape == (30, 4)


@pytest.mark.skipif(not espeak_available(), reason="needs espeak-ng (installed by make test)")
def test_synthetic_speech_has_pauses_where_the_clock_slows() -> None:
    pool = synthetic_pool(library_sentences()[:20], PairingConfig(utterances=2, sentences=(2, 2), pause_s=(0.8, 0.8)))
    assert len(pool) == 2 and not any(u.recorded for u in pool)
    for u in pool:
        assert u.audio.shape == (u.frames, FEATURE_DIM) and u.frames > 60 and np.isfinite(u.audio).all()
        assert u.clock.mean() == pytest.approx(1.0)
        assert np.corrcoef(u.audio[:, ENERGY], u.clock)[0, 1] > 0.5


def test_sampler_pairs_styled_windows_with_speech_and_its_words() -> None:
    rng = np.random.default_rng(0)
    t = np.arange(200)[:, None]
    motion = np.concatenate([np.zeros((200, 3)), np.sin(t / 7.0 + np.arange(13)[None, :])], axis=1).astype(np.float32)
    styled = [Clip("styled", motion, style="happy")]
    speech = PairedSpeech(rng.normal(size=(150, FEATURE_DIM)).astype(np.float32), np.r_[np.full(75, 0.5), np.full(75, 1.5)])
    cfg = GeneratorConfig(window=60, seed_frames=10, p_drop_audio=0.0, p_drop_text=0.0, motion_dim=16, basis_dims=0)
    norm = Normalizer.fit(motion.astype(np.float64))
    table = {"happy": np.eye(384, dtype=np.float32)[:1]}
    paired = WindowSampler(styled, [], cfg, norm, table, p_speech=0.0, paired=[speech], p_paired=1.0).sample(50, rng)
    assert paired.keep[:, 0].all() and not paired.keep[:, 1].any() and not paired.text.any()  # espeak-ng: no words
    assert paired.audio.any(axis=(1, 2)).all() and paired.style[:, 0].all()
    silent = WindowSampler(styled, [], cfg, norm, table, p_speech=0.0, paired=[speech], p_paired=0.0).sample(50, rng)
    assert not silent.keep[:, 0].any() and not silent.audio.any()
    # Recorded speech brings its own words: speech, text and the style prompt in one window, as at run time.
    words = rng.normal(size=(150, 384)).astype(np.float32)
    recorded = PairedSpeech(speech.audio, speech.clock, recorded=True, text=words)
    told = WindowSampler(styled, [], cfg, norm, table, p_speech=0.0, paired=[recorded], p_paired=1.0).sample(50, rng)
    assert told.text.any(axis=(1, 2)).all() and told.style[:, 0].all()
    # Only the named contents are paired: a clip of another content keeps its silence.
    talking = [Clip("talking", motion, style="happy", content="respond"), Clip("waving", motion, style="happy", content="wave")]
    some = WindowSampler(talking, [], cfg, norm, table, p_speech=0.0, paired=[recorded], p_paired=1.0,
                         paired_contents=frozenset({"respond"}))
    assert 0.3 < some.sample(200, rng).keep[:, 0].mean() < 0.7  # the two clips are drawn equally often
    only_waving = WindowSampler(talking[1:], [], cfg, norm, table, p_speech=0.0, paired=[recorded], p_paired=1.0,
                                paired_contents=frozenset({"respond"}))
    assert not only_waving.sample(50, rng).keep[:, 0].any()


def test_speech_windows_carry_the_normal_style_at_their_share() -> None:
    rng = np.random.default_rng(2)
    motion = rng.normal(size=(200, 16)).astype(np.float32)
    take = Clip("take", motion, rng.normal(size=(200, FEATURE_DIM)).astype(np.float32))
    cfg = GeneratorConfig(window=60, seed_frames=10, p_drop_style=0.0, motion_dim=16, basis_dims=0)
    norm = Normalizer.fit(motion.astype(np.float64))
    table = {"normal": np.eye(384, dtype=np.float32)[:1]}

    def styled_share(p: float) -> float:
        batch = WindowSampler([], [take], cfg, norm, table, p_speech=1.0, p_speech_normal=p).sample(400, rng)
        return float(batch.keep[:, 2].mean())

    assert styled_share(0.0) == 0.0 and styled_share(1.0) == 1.0
    assert 0.4 < styled_share(0.5) < 0.6


def test_library_sentences_are_plain_text() -> None:
    sentences = library_sentences()
    assert len(sentences) > 200 and all(s.strip() and "\n" not in s for s in sentences)


def test_recorded_speech_is_pooled_once_per_recording_and_drawn_at_its_share() -> None:
    rng = np.random.default_rng(1)
    audio = rng.normal(size=(300, FEATURE_DIM)).astype(np.float32)
    take = Clip("take", np.zeros((300, 16), np.float32), audio)
    mirror = Clip("take-mirror", np.ones((300, 16), np.float32), take.audio)
    pool = recorded_pool([take, mirror, Clip("styled", np.zeros((50, 16), np.float32), style="happy")], PairingConfig())
    assert len(pool) == 1 and pool[0].recorded and pool[0].frames == 300 and pool[0].text is None
    worded = Clip("worded", np.zeros((300, 16), np.float32), audio, np.ones((300, 384), np.float32))
    assert recorded_pool([worded], PairingConfig())[0].text is worded.text
    synthetic = [PairedSpeech(audio[:100], np.ones(100)), PairedSpeech(audio[:300], np.ones(300))]
    w = pick_weights(pool + synthetic, recorded_share=0.25)
    np.testing.assert_allclose(w, [0.25, 0.75 * 0.25, 0.75 * 0.75])
    np.testing.assert_allclose(pick_weights(synthetic, 0.25), [0.25, 0.75])  # no recording: by length alone
