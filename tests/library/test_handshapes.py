import numpy as np
import pytest

from gesticulate.library.handshapes import EXTENDED, SHAPES
from gesticulate.motion.hands import FINGERS, apply_hand_shape
from gesticulate.motion.kinematics import forward_kinematics
from gesticulate.motion.rotations import quat_identity, quat_rotate


def fingertips(skeleton, rotations, side="Right"):
    """World fingertip positions (end sites) and the wrist, for one frame of local rotations."""
    pos, glob = forward_kinematics(skeleton, rotations)
    tips = {}
    for f in FINGERS:
        j = skeleton.index(f"{side}Hand{f}3")
        tips[f] = pos[j] + quat_rotate(glob[j], skeleton.end_sites[j])
    return tips, pos[skeleton.index(f"{side}Hand")]


def _tips(skeleton, shape, side="Right"):
    rot = apply_hand_shape(quat_identity((skeleton.num_joints,)), skeleton, side, SHAPES[shape])
    return fingertips(skeleton, rot, side)


@pytest.mark.parametrize("shape", sorted(EXTENDED))
def test_extended_fingers_reach_out_and_the_others_curl(skeleton, shape):
    tips, wrist = _tips(skeleton, shape)
    for f in ("Index", "Middle", "Ring", "Pinky"):
        reach = np.linalg.norm(tips[f] - wrist)
        if f in EXTENDED[shape]:
            assert reach > 15.0, f"{shape}: {f} should be straight"
        else:
            assert reach < 9.0, f"{shape}: {f} should be curled"


def test_ok_sign_closes_a_ring_and_pinch_leaves_a_gap(skeleton):
    ok, _ = _tips(skeleton, "ok")
    pinch, _ = _tips(skeleton, "pinch")
    assert np.linalg.norm(ok["Thumb"] - ok["Index"]) < 2.0
    assert 1.5 < np.linalg.norm(pinch["Thumb"] - pinch["Index"]) < 4.0


def test_shapes_mirror_between_hands(skeleton):
    left, _ = _tips(skeleton, "three", "Left")
    right, _ = _tips(skeleton, "three", "Right")
    for f in FINGERS:
        np.testing.assert_allclose(left[f] * [-1, 1, 1], right[f], atol=1e-9)
