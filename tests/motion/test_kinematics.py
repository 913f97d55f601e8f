import numpy as np

from gesticulate.motion.kinematics import forward_kinematics, global_rotations, local_from_global
from gesticulate.motion.rotations import axis_angle_to_quat, quat_identity
from gesticulate.skeleton import Skeleton
from tests.conftest import smooth_motion


def test_rest_pose_is_a_world_aligned_t_pose(skeleton):
    pos, _glob = forward_kinematics(skeleton, quat_identity((skeleton.num_joints,)))
    np.testing.assert_allclose(pos, skeleton.rest_positions())
    top = pos[skeleton.index("Head")] + skeleton.end_sites[skeleton.index("Head")]
    assert 160 <= top[1] <= 185, "a person of about 170 cm"
    left, right = pos[skeleton.index("LeftHand")], pos[skeleton.index("RightHand")]
    assert left[0] > 60 and right[0] < -60 and abs(left[1] - pos[skeleton.index("LeftArm")][1]) < 1e-9
    assert np.min(pos[:, 1]) >= 0.0, "feet on or above the floor"


def test_fk_of_a_two_bone_chain():
    sk = Skeleton(("a", "b", "c"), (-1, 0, 1), np.array([[0, 0, 0], [1.0, 0, 0], [1.0, 0, 0]]))
    q = quat_identity((3,))
    q[0] = axis_angle_to_quat(np.array([0, 0, np.pi / 2]))
    q[1] = axis_angle_to_quat(np.array([0, 0, np.pi / 2]))
    pos, _ = forward_kinematics(sk, q)
    np.testing.assert_allclose(pos, [[0, 0, 0], [0, 1, 0], [-1, 1, 0]], atol=1e-12)


def test_global_local_inverse(skeleton):
    m = smooth_motion(skeleton)
    glob = global_rotations(skeleton, m.rotations)
    back = local_from_global(skeleton, glob)
    np.testing.assert_allclose(np.abs(np.sum(back * m.rotations, -1)), 1.0, atol=1e-12)
