from pathlib import Path

import numpy as np
import pytest

from gesticulate.diffusion.config import GeneratorConfig
from gesticulate.diffusion.representation import MotionBasis, Normalizer
from gesticulate.text.encoder import default_encoder
from gesticulate.training.data import (
    CONVERSATIONAL,
    is_bandai_holdout,
    load_bandai_clips,
    load_beat2_folder,
    load_beat_folder,
    mirrored,
    split_clip,
)
from gesticulate.training.windows import WindowSampler
from gesticulate.transcript.textgrid import read_textgrid
from tests.training.speech_data import WORDS, write_beat2_folder, write_beat_folder, write_textgrid_words


def test_textgrid_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "a.TextGrid"
    write_textgrid_words(path, WORDS, 3.0)
    assert read_textgrid(path) == WORDS


def test_real_beat2_textgrid(data_root: Path) -> None:
    words = read_textgrid(data_root / "beat2" / "2_scott_0_1_1.TextGrid")
    assert len(words) > 150 and words[0].text == "the" and words[0].start == pytest.approx(1.42)


def test_beat_folder_loads_speech_words_and_motion(tmp_path: Path) -> None:
    clips = load_beat_folder(write_beat_folder(tmp_path / "beat"), default_encoder())
    assert [c.name for c in clips] == ["beat-1-1_wayne_0_1_1", "beat-1-1_wayne_0_2_2"]
    c = clips[0]
    assert c.motion.shape == (90, 315) and c.audio.shape == (90, 44) and c.text.shape == (90, 384)
    assert c.text[12].any() and not c.text[3].any()  # "hello" at 0.3-0.7 s, silence before
    assert c.mirror_motion.shape == c.motion.shape and not np.allclose(c.mirror_motion, c.motion)
    assert mirrored(c).audio is c.audio


def test_beat2_folder_layout(tmp_path: Path, data_root: Path) -> None:
    root = write_beat2_folder(tmp_path / "beat2", data_root / "beat2" / "smplx_reference_1_wayne_0_1_1.bvh")
    clips = load_beat2_folder(root, default_encoder())
    assert len(clips) == 1 and clips[0].frames == 90 and clips[0].words == tuple(WORDS)
    train, held = split_clip(clips[0])
    assert (train.frames, held.frames) == (72, 18)
    assert held.words == () and len(train.words) == 3


def test_bandai_split_holds_out_whole_takes(data_root: Path) -> None:
    from gesticulate.importers.catalog import find_takes

    takes = [t for t in find_takes(data_root) if t.source == "bandai" and t.name in CONVERSATIONAL]
    held = [t for t in takes if is_bandai_holdout(t)]
    assert 40 <= len(held) <= 70 and {t.style for t in held} >= {"active", "elderly", "exhausted", "normal", "tired"}
    clips = load_bandai_clips(data_root, "holdout")
    assert len(clips) == len(held) and all(c.style for c in clips)


def test_window_sampler_drops_conditions_independently(tmp_path: Path) -> None:
    clips = load_beat_folder(write_beat_folder(tmp_path / "beat", takes=1, seconds=5.0), default_encoder())
    cfg = GeneratorConfig(window=60, seed_frames=10, p_drop_audio=0.5, p_drop_text=0.5, p_drop_style=0.5, p_drop_seed=0.5,
                          motion_dim=16, basis_dims=16)
    styled = [clips[0].slice(0, 150, "styled")]
    styled[0].style, styled[0].audio, styled[0].text = "happy", None, None
    raw = np.concatenate([c.motion for c in clips]).astype(np.float64)
    norm = Normalizer.fit(raw)
    basis = MotionBasis.fit(norm.encode(raw), norm, 16)
    table = {"happy": np.eye(384, dtype=np.float32)[:3], "normal": np.eye(384, dtype=np.float32)[3:5]}
    with pytest.raises(ValueError, match="basis"):
        WindowSampler(styled, clips, cfg, norm, table, p_speech=0.5)
    sampler = WindowSampler(styled, clips, cfg, norm, table, p_speech=0.5, basis=basis)
    b = sampler.sample(400, np.random.default_rng(0))
    assert b.x0.shape == (400, 60, 16) and b.seed.shape == (400, 10, 16) and b.keep.shape == (400, 4)
    np.testing.assert_array_equal(b.seed, b.x0[:, :10])
    for c in range(4):
        assert 0.1 < b.keep[:, c].mean() < 0.7
    # Dropped audio is zeroed; styled (Bandai-like) windows never carry audio.
    assert not b.audio[b.keep[:, 0] == 0].any()
    assert b.keep[:, 0].sum() <= b.keep[:, 1].sum() + 200  # both come only from speech windows
    styled_rows = b.style[:, :3].any(axis=1)
    assert not b.keep[styled_rows, 0].any()
