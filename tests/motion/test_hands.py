import numpy as np

from gesticulate.motion.hands import RELAXED, HandShape, apply_hand_shape
from gesticulate.motion.kinematics import forward_kinematics
from gesticulate.motion.rotations import quat_identity


def _tips(skeleton, rot):
    pos, _glob = forward_kinematics(skeleton, rot)
    return pos


def test_relaxed_fingers_curl_towards_the_palm_on_both_hands(skeleton):
    rot = quat_identity((skeleton.num_joints,))
    for side in ("Left", "Right"):
        rot = apply_hand_shape(rot, skeleton, side, RELAXED)
    pos = _tips(skeleton, rot)
    for side in ("Left", "Right"):
        hand_y = pos[skeleton.index(f"{side}Hand"), 1]
        for finger in ("Index", "Middle", "Ring", "Pinky"):
            assert pos[skeleton.index(f"{side}Hand{finger}3"), 1] < hand_y - 1.0, f"{side} {finger} curls down"
    # Mirror symmetry: left and right fingertips reflect through x = 0.
    left = pos[skeleton.index("LeftHandIndex3")]
    right = pos[skeleton.index("RightHandIndex3")]
    np.testing.assert_allclose(left * [-1, 1, 1], right, atol=1e-9)


def test_flat_shape_is_the_rest_pose(skeleton):
    flat = HandShape(flex={})
    rot = apply_hand_shape(quat_identity((skeleton.num_joints,)), skeleton, "Left", flat)
    np.testing.assert_allclose(_tips(skeleton, rot), skeleton.rest_positions(), atol=1e-9)
