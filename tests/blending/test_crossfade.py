"""Eq. 25 on the generator's features: a clip's ends blended into the generated motion around it."""

import numpy as np

from gesticulate.blending.clips import Clip
from gesticulate.blending.crossfade import crossfade_seams, fade_weights
from gesticulate.blending.smoothness import joint_accelerations, peak_acceleration_near, reference_acceleration
from gesticulate.diffusion.representation import Normalizer, features_to_motion, motion_to_features
from gesticulate.importers.catalog import find_takes
from gesticulate.retrieval.inference import Placement
from gesticulate.skeleton import canonical_skeleton


def _clip(features: np.ndarray, start: int, h: int) -> Clip:
    return Clip(Placement("u", "T", start / 30.0, (start + len(features)) / 30.0, 0, "w", 1.0), start, features, h, h)


def test_fade_weights_rise_strictly_inside_zero_one():
    a = fade_weights(8)
    assert np.all(np.diff(a) > 0) and a[0] > 0 and a[-1] < 1
    np.testing.assert_allclose(a + a[::-1], 1.0)


def test_crossfade_blends_only_the_clip_ends():
    rng = np.random.default_rng(0)
    timeline = rng.standard_normal((100, 5)).astype(np.float32)
    unit = rng.standard_normal((30, 5)).astype(np.float32)
    out = crossfade_seams(timeline, [_clip(unit, 40, 6)])
    np.testing.assert_array_equal(out[:40], timeline[:40])  # before the clip: as generated
    np.testing.assert_array_equal(out[70:], timeline[70:])  # after it
    a = fade_weights(6)[:, None]
    np.testing.assert_allclose(out[40:46], (1 - a) * timeline[40:46] + a * unit[:6], rtol=1e-6)
    np.testing.assert_allclose(out[64:70], (1 - a) * unit[-6:] + a * timeline[64:70], rtol=1e-6)


def test_crossfade_is_smoother_than_a_cut_on_real_takes(data_root):
    takes = [t for t in find_takes(data_root) if t.source == "bandai" and t.name in ("bye", "guide", "respond")][:6]
    motions = [t.load() for t in takes]
    ref = reference_acceleration(motions)
    sk = canonical_skeleton()
    cut_peaks, fade_peaks = [], []
    for m in motions:
        # The take's first half is the generated side, its second half the unit: same body, other poses.
        f = motion_to_features(m)
        norm = Normalizer.fit(f)
        half = len(f) // 2
        at = half // 2
        assert at > 12
        timeline = norm.encode(f[:half]).astype(np.float32)
        unit = norm.encode(f[half : 2 * half - at]).astype(np.float32)
        cut = timeline.copy()
        cut[at:] = unit
        # As generation leaves it: the clip's core held, the generated side running on under its fade-in.
        generated = timeline.copy()
        generated[at + 12 :] = unit[12:]
        fade = crossfade_seams(generated, [Clip(_clip(unit, at, 12).placement, at, unit, 12, 0)])
        to_motion = [features_to_motion(norm.decode(x.astype(np.float64)), sk) for x in (cut, fade)]
        cut_peaks.append(peak_acceleration_near(to_motion[0], [at]))
        fade_peaks.append(peak_acceleration_near(to_motion[1], [at, at + 12]))
        assert np.all(np.isfinite(joint_accelerations(to_motion[1])))
    # A hard cut jumps; a 0.4 s cross-fade brings most seams down towards real motion.
    assert np.median(fade_peaks) < 0.5 * np.median(cut_peaks)
    assert np.median(fade_peaks) < 4.0 * ref
