import itertools

import numpy as np
import pytest

from gesticulate.blending.crossfade import concatenate, crossfade, fade_weights
from gesticulate.blending.seams import joint_accelerations, peak_acceleration_near, reference_acceleration
from gesticulate.importers.catalog import find_takes
from tests.conftest import smooth_motion


def test_fade_weights_rise_strictly_inside_zero_one():
    a = fade_weights(8)
    assert np.all(np.diff(a) > 0) and a[0] > 0 and a[-1] < 1
    np.testing.assert_allclose(a + a[::-1], 1.0)


def test_crossfade_keeps_the_ends_and_the_length(skeleton):
    a = smooth_motion(skeleton, frames=40, seed=1)
    b = smooth_motion(skeleton, frames=30, seed=2)
    out = crossfade(a, b, 10)
    assert out.num_frames == 60
    np.testing.assert_allclose(out.rotations[:30], a.rotations[:30])
    np.testing.assert_allclose(np.abs(np.sum(out.rotations[50:] * b.rotations[20:], -1)), 1.0, atol=1e-9)


def test_crossfade_rejects_mismatched_rates(skeleton):
    a = smooth_motion(skeleton, frames=10, fps=30.0)
    b = smooth_motion(skeleton, frames=10, fps=60.0)
    with pytest.raises(ValueError):
        crossfade(a, b, 4)


def test_crossfade_is_smoother_than_a_cut_on_real_takes(data_root):
    takes = [t for t in find_takes(data_root) if t.source == "bandai" and t.name in ("bye", "guide", "respond")][:6]
    motions = [t.load() for t in takes]
    ref = reference_acceleration(motions)
    cut_peaks, fade_peaks = [], []
    for a, b in itertools.pairwise(motions):
        mid_a, mid_b = a.slice(0, a.num_frames // 2), b.slice(b.num_frames // 2, b.num_frames)
        cut = concatenate([mid_a, mid_b])
        cut_peaks.append(peak_acceleration_near(cut, [mid_a.num_frames]))
        fade = crossfade(mid_a, mid_b, 12)
        fade_peaks.append(peak_acceleration_near(fade, [mid_a.num_frames - 12, mid_a.num_frames]))
        assert np.all(np.isfinite(joint_accelerations(fade)))
    # A hard cut jumps; a 0.4 s cross-fade brings most seams down towards real motion.
    assert np.median(fade_peaks) < 0.5 * np.median(cut_peaks)
    assert np.median(fade_peaks) < 4.0 * ref
