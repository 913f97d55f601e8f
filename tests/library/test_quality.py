import numpy as np

from gesticulate.library.bandai import mapped_steps
from gesticulate.library.quality import FLIP_BOUND_DEG, MEASURED_P999_DEG, is_clean, max_rotation_step, rotation_steps
from gesticulate.motion.rotations import axis_angle_to_quat
from tests.conftest import smooth_motion


def test_a_sign_flip_is_not_a_step_but_a_jump_is(skeleton):
    m = smooth_motion(skeleton, amplitude=0.3)
    flipped = m.rotations.copy()
    flipped[10:] *= -1.0  # the same rotations: q and -q
    assert np.max(rotation_steps(flipped)) == np.max(rotation_steps(m.rotations))
    assert is_clean(m)
    jumped = m.rotations.copy()
    jumped[20, 7] = axis_angle_to_quat(np.array([0.0, np.pi * 0.9, 0.0]))
    m.rotations = jumped
    assert max_rotation_step(m) > 90.0 and not is_clean(m)
    m.rotations = np.where(np.arange(m.num_frames)[:, None, None] == 5, np.nan, flipped)
    assert not is_clean(m)


def test_the_bound_is_twice_the_measured_percentile(library):
    measured = library.info["bandai_rotation_step_p999_deg"]
    assert abs(measured - MEASURED_P999_DEG) < 0.1
    assert FLIP_BOUND_DEG == library.info["flip_bound_deg"] == 2.0 * MEASURED_P999_DEG


def test_real_takes_stay_mostly_under_the_bound(data_root):
    from gesticulate.importers.catalog import find_takes

    takes = [t for t in find_takes(data_root) if t.source == "bandai"][::40]
    steps = np.concatenate([mapped_steps(t.load()) for t in takes])
    assert np.percentile(steps, 99.9) < FLIP_BOUND_DEG
