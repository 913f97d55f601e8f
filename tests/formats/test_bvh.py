import bvhio
import numpy as np
import pytest

from gesticulate.formats.bvh import BvhError, format_bvh, parse_bvh, read_bvh, write_bvh
from gesticulate.motion.rotations import quat_to_matrix
from tests.conftest import smooth_motion

SMALL = """HIERARCHY
ROOT root
{
\tOFFSET 0 10 0
\tCHANNELS 6 Zrotation Xposition Yposition Xrotation Zposition Yrotation
\tJOINT arm
\t{
\t\tOFFSET 5 0 0
\t\tCHANNELS 3 Yrotation Zrotation Xrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 4 0 0
\t\t}
\t}
\tJOINT leg
\t{
\t\tOFFSET 0 -5 0
\t\tCHANNELS 1 Zrotation
\t}
}
MOTION
Frames: 2
Frame Time: 0.016666667
0 1 2 0 3 0 90 0 0 0
90 1 2 0 3 0 0 0 0 -90
"""


def test_round_trip_is_exact(tmp_path, skeleton):
    m = smooth_motion(skeleton, frames=30, amplitude=1.4)
    path = tmp_path / "m.bvh"
    write_bvh(path, m)
    back = read_bvh(path).to_motion()
    assert back.skeleton.names == skeleton.names
    np.testing.assert_allclose(back.skeleton.offsets[1:], skeleton.offsets[1:], atol=1e-6)
    np.testing.assert_allclose(back.skeleton.offsets[0], 0.0)
    np.testing.assert_allclose(back.root_positions, m.root_positions, atol=1e-4)
    np.testing.assert_allclose(quat_to_matrix(back.rotations), quat_to_matrix(m.rotations), atol=1e-4)
    np.testing.assert_allclose(back.positions(), m.positions(), atol=1e-3)
    assert back.fps == pytest.approx(30.0, rel=1e-6)


@pytest.mark.parametrize("order", ["XYZ", "ZYX", "YXZ"])
def test_any_written_rotation_order_reads_back(order, skeleton):
    m = smooth_motion(skeleton, frames=5, amplitude=1.0, seed=4)
    back = parse_bvh(format_bvh(m, rotation_order=order)).to_motion()
    np.testing.assert_allclose(back.positions(), m.positions(), atol=1e-3)


def test_mixed_channel_orders_partial_channels_end_sites_and_crlf():
    for text in (SMALL, SMALL.replace("\n", "\r\n"), SMALL.replace("\t", "    ")):
        bvh = parse_bvh(text)
        assert bvh.skeleton.names == ("root", "arm", "leg")
        assert bvh.fps == pytest.approx(60.0)
        np.testing.assert_allclose(bvh.skeleton.end_sites[1], [4, 0, 0])
        pos, _ = bvh.global_transforms()
        # Frame 0: root at (1, 2, 3); arm turned 90 degrees about Y after the root.
        np.testing.assert_allclose(pos[0, 0], [1, 2, 3])
        np.testing.assert_allclose(pos[0, 1], [6, 2, 3], atol=1e-9)
        # Frame 1: root rotated 90 about Z, so the arm offset (5,0,0) points up; leg turned -90 about Z.
        np.testing.assert_allclose(pos[1, 1], [1, 7, 3], atol=1e-9)
        np.testing.assert_allclose(pos[1, 2], [6, 2, 3], atol=1e-9)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "no MOTION"),
        ("HIERARCHY\nROOT a\n{\nOFFSET 0 0\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n", "expected a number"),
        ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Wrotation\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n",
         "bad channels"),
        ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n1 2\n", "ends early"),
        ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0\n1\n", "frame time"),
        ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\nnan\n", "not finite"),
        ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nJOINT a\n{\nOFFSET 0 0 0\n}\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n", "twice"),
        ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n", "MOTION"),
    ],
)
def test_malformed_files_raise_clear_errors(text, message):
    with pytest.raises(BvhError, match=message):
        parse_bvh(text)


def test_independent_parser_sees_the_same_joint_positions(tmp_path, skeleton):
    m = smooth_motion(skeleton, frames=12, amplitude=1.2, seed=7)
    path = tmp_path / "m.bvh"
    write_bvh(path, m)
    ours = m.positions()
    root = bvhio.readAsHierarchy(str(path))
    for frame in (0, 5, 11):
        root.loadPose(frame)
        for joint, _, _ in root.layout():
            p = joint.PositionWorld
            np.testing.assert_allclose([p.x, p.y, p.z], ours[frame, skeleton.index(joint.Name)], atol=1e-3)


def test_huge_angles_are_taken_modulo_a_turn() -> None:
    """Found by fuzzing: 1e200 degrees overflowed the axis-angle conversion into NaN quaternions."""
    import numpy as np

    from gesticulate.formats.bvh import parse_bvh

    text = ("HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
            " End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.033333\n"
            "0 0 0 1e200 0 0\n0 0 0 390 -370 0\n")
    m = parse_bvh(text).to_motion()
    assert np.all(np.isfinite(m.rotations))
    same = parse_bvh(text.replace("390 -370", "30 -10")).to_motion()
    np.testing.assert_allclose(np.abs(np.sum(m.rotations[1] * same.rotations[1], -1)), 1.0, atol=1e-9)
