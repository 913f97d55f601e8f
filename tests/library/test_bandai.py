import numpy as np
import pytest

from gesticulate.library.bandai import TrimConfig, conversational_takes, gesturing_side, trim_window, upper_body_speed
from gesticulate.motion.motion import Motion


def test_trim_keeps_the_movement_and_a_margin():
    speed = np.zeros(200)
    speed[60:120] = np.hanning(60) * 5.0
    start, stop = trim_window(speed, 30.0, TrimConfig(threshold=0.1, margin_s=0.2))
    moving = np.flatnonzero(speed > 0.5)
    assert start == moving[0] - 6 and stop == moving[-1] + 1 + 6


def test_trim_never_goes_below_the_minimum_length():
    speed = np.zeros(100)
    speed[50] = 1.0
    start, stop = trim_window(speed, 30.0, TrimConfig(min_seconds=1.0))
    assert stop - start >= 30


@pytest.fixture(scope="module")
def takes(data_root):
    return {t.path.stem: t for t in conversational_takes(data_root)}


def test_conversational_takes_cover_both_datasets(takes):
    contents = {t.name for t in takes.values()}
    assert {"bow", "bye", "byebye", "guide", "call", "wave-left-hand", "raise-up-both-hands"} <= contents
    assert sum("wave-left-hand" in k for k in takes) == 35


@pytest.mark.parametrize("stem", ["dataset-2_wave-left-hand_normal_001", "dataset-1_bow_happy_001"])
def test_stillness_around_a_real_take_is_cut_back_to_the_margin(takes, stem):
    """The takes are cut close to the gesture already; padded with a second of stillness
    at each end (as a raw capture would be), trimming must find the take again."""
    m = takes[stem].load()
    pad = 30
    def padded(a):
        return np.concatenate([np.repeat(a[:1], pad, 0), a, np.repeat(a[-1:], pad, 0)])

    still = Motion(m.skeleton, m.fps, padded(m.root_positions), padded(m.rotations))
    speed = upper_body_speed(still)
    start, stop = trim_window(speed, still.fps)
    assert pad - 7 <= start and stop <= pad + m.num_frames + 7  # the added stillness is gone, margins aside
    assert speed[start:stop].sum() >= 0.9 * speed.sum()  # and the movement is all there


def test_gesturing_side_finds_the_waving_hand(takes):
    assert gesturing_side(takes["dataset-2_wave-left-hand_normal_001"].load()) == "left"
    assert gesturing_side(takes["dataset-2_wave-right-hand_normal_001"].load()) == "right"
    assert gesturing_side(takes["dataset-2_wave-both-hands_normal_001"].load()) == "both"
