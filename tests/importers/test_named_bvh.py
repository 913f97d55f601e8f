import numpy as np
import pytest

from gesticulate.formats.bvh import format_bvh, parse_bvh
from gesticulate.importers.detect import import_bvh_text
from gesticulate.importers.named_bvh import detect_rig
from tests.conftest import smooth_motion
from tests.importers.rigs import write_rig_bvh


def _body_relative(motion):
    pos = motion.positions()
    return pos - pos[:, :1]


def _canonical_test_motion(skeleton, frames, fps):
    # Fingers, spine and arms all move; amplitude kept human (about 30 degrees).
    return smooth_motion(skeleton, frames=frames, fps=fps, amplitude=0.5, seed=11)


def test_beat_75_joint_rig_at_120_fps_comes_back_unchanged(skeleton):
    m = _canonical_test_motion(skeleton, frames=121, fps=120.0)
    text = write_rig_bvh(m, "beat", fps=120.0)
    bvh = parse_bvh(text)
    assert bvh.skeleton.num_joints == 75
    assert detect_rig(bvh)[0] == "beat"
    out = import_bvh_text(text, name="beat_take")
    assert out.fps == 30.0 and out.num_frames == 31
    assert out.meta["source"] == "beat"
    np.testing.assert_allclose(_body_relative(out), _body_relative(m)[::4], atol=1e-3)


def test_mocca_51_joint_rig_z_up_metres_60_fps(skeleton):
    m = _canonical_test_motion(skeleton, frames=61, fps=60.0)
    # This rig has no Spine2: a motion it can carry keeps that joint still.
    m.rotations[:, skeleton.index("Spine2")] = [0.0, 0.0, 0.0, 1.0]
    text = write_rig_bvh(m, "mocca", fps=60.0, z_up=True, scale=0.01)
    bvh = parse_bvh(text)
    assert bvh.skeleton.num_joints == 51
    assert detect_rig(bvh)[0] == "mocca"
    out = import_bvh_text(text)
    assert out.fps == 30.0 and out.num_frames == 31
    np.testing.assert_allclose(_body_relative(out), _body_relative(m)[::2], atol=1e-3)


def test_canonical_bvh_imports_as_itself(skeleton):
    m = _canonical_test_motion(skeleton, frames=10, fps=30.0)
    out = import_bvh_text(format_bvh(m))
    assert out.meta["source"] == "canonical"
    np.testing.assert_allclose(_body_relative(out), _body_relative(m), atol=1e-3)


def test_unknown_rig_names_what_is_missing():
    text = (
        "HIERARCHY\nROOT pelvis\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n}\n"
        "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n"
    )
    with pytest.raises(ValueError, match="unknown BVH rig"):
        import_bvh_text(text)
