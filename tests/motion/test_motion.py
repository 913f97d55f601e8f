import numpy as np
import pytest

from gesticulate.motion.motion import Motion, mirror, resample
from gesticulate.motion.rotations import quat_angle, quat_conjugate, quat_multiply
from tests.conftest import smooth_motion


def test_resample_60_to_30_keeps_every_other_frame(skeleton):
    m60 = smooth_motion(skeleton, frames=121, fps=60.0)
    m30 = resample(m60, 30.0)
    assert m30.fps == 30.0 and m30.num_frames == 61
    np.testing.assert_allclose(np.abs(np.sum(m30.rotations * m60.rotations[::2], -1)), 1.0, atol=1e-9)
    np.testing.assert_allclose(m30.root_positions, m60.root_positions[::2], atol=1e-9)


def test_resample_halfway_is_the_slerp_midpoint(skeleton):
    m = smooth_motion(skeleton, frames=4, fps=10.0)
    up = resample(m, 20.0)
    assert up.num_frames == 7
    a, b, mid = m.rotations[1], m.rotations[2], up.rotations[3]
    # The midpoint is equally far (in angle) from both ends, and on the arc.
    da = quat_angle(quat_multiply(quat_conjugate(a), mid))
    db = quat_angle(quat_multiply(quat_conjugate(mid), b))
    np.testing.assert_allclose(da, db, atol=1e-9)
    np.testing.assert_allclose(da + db, quat_angle(quat_multiply(quat_conjugate(a), b)), atol=1e-9)


def test_mirror_reflects_positions_and_swaps_sides(skeleton):
    m = smooth_motion(skeleton)
    mm = mirror(m)
    pos, pos_m = m.positions(), mm.positions()
    perm = np.array(skeleton.mirror)
    reflected = pos[:, perm] * np.array([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(pos_m, reflected, atol=1e-9)
    back = mirror(mm)
    np.testing.assert_allclose(back.positions(), pos, atol=1e-9)


def test_motion_checks_shapes(skeleton):
    with pytest.raises(ValueError):
        Motion(skeleton, 30.0, np.zeros((3, 3)), np.zeros((3, 5, 4)))
    with pytest.raises(ValueError):
        Motion(skeleton, 0.0, np.zeros((1, 3)), np.zeros((1, skeleton.num_joints, 4)))
