import numpy as np
import pytest

from gesticulate.library.pose import ArmTarget, Key, KeyPose, keys_to_motion, rotation_mapping, schedule, twist_about
from gesticulate.library.quality import max_rotation_step
from gesticulate.motion.kinematics import forward_kinematics
from gesticulate.motion.rotations import axis_angle_to_quat, quat_multiply, quat_rotate


def _world(poser, pose):
    pos, glob = forward_kinematics(poser.skeleton, poser.rotations(pose))
    return pos, glob


@pytest.mark.parametrize("wrist", [(-20.0, 138.0, 28.0), (-14.0, 128.0, 46.0), (-22.0, 163.0, 14.0), (-5.0, 124.0, 27.0)])
def test_two_bone_solve_puts_the_wrist_on_its_target(poser, wrist):
    pos, _ = _world(poser, KeyPose(arms={"Right": ArmTarget(wrist=wrist)}))
    np.testing.assert_allclose(pos[poser.joint["RightHand"]], wrist, atol=1e-6)


def test_out_of_reach_targets_stretch_the_arm_towards_them(poser):
    far = np.array([-17.0, 137.0, 200.0])
    pos, _ = _world(poser, KeyPose(arms={"Right": ArmTarget(wrist=tuple(far))}))
    reach = pos[poser.joint["RightHand"]] - poser.shoulder("Right")
    assert np.linalg.norm(reach) == pytest.approx(53.0, abs=0.2)
    assert reach[2] > 52.0


def test_elbow_swivels_down_and_out_not_up(poser):
    pos, _ = _world(poser, KeyPose(arms={"Right": ArmTarget(wrist=(-20.0, 138.0, 28.0))}))
    elbow = pos[poser.joint["RightForeArm"]]
    assert elbow[1] < 125.0 and elbow[0] < -17.0


def test_hand_frame_follows_finger_and_palm_directions(poser):
    fingers, palm = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    target = ArmTarget(wrist=(-21.0, 138.0, 28.0), finger_dir=tuple(fingers), palm=tuple(palm))
    _, glob = _world(poser, KeyPose(arms={"Right": target}))
    hand = glob[poser.joint["RightHand"]]
    np.testing.assert_allclose(quat_rotate(hand, [-1.0, 0.0, 0.0]), fingers, atol=1e-6)
    np.testing.assert_allclose(quat_rotate(hand, [0.0, -1.0, 0.0]), palm, atol=1e-6)
    # Palm to the listener, fingers up: the right thumb is on the body's midline side.
    assert quat_rotate(hand, [0.0, 0.0, 1.0])[0] > 0.99


def test_segment_directions_are_met_exactly(poser):
    up, fwd = (0.0, 0.6, 0.8), (0.0, 0.0, 1.0)
    pos, _ = _world(poser, KeyPose(arms={"Left": ArmTarget(upper_dir=up, fore_dir=fwd)}))
    j = poser.joint
    upper = pos[j["LeftForeArm"]] - pos[j["LeftArm"]]
    fore = pos[j["LeftHand"]] - pos[j["LeftForeArm"]]
    np.testing.assert_allclose(upper / np.linalg.norm(upper), up, atol=1e-6)
    np.testing.assert_allclose(fore / np.linalg.norm(fore), fwd, atol=1e-6)


def test_natural_rest_hangs_the_arms_beside_the_thighs(poser):
    pos, _ = _world(poser, KeyPose())
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        hand = pos[poser.joint[f"{side}Hand"]]
        assert 80.0 < hand[1] < 95.0
        assert sign * hand[0] > pos[poser.joint[f"{side}UpLeg"]][0] * sign + 5.0


def test_rotation_mapping_and_twist():
    q = rotation_mapping(np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]), np.array([0, 0, 1.0]))
    np.testing.assert_allclose(quat_rotate(q, [1.0, 0, 0]), [0, 1.0, 0], atol=1e-9)
    twist = axis_angle_to_quat(np.array([0.7, 0.0, 0.0]))
    swing = axis_angle_to_quat(np.array([0.0, 0.3, 0.2]))
    np.testing.assert_allclose(np.abs(twist_about(quat_multiply(swing, twist), np.array([1.0, 0, 0]))), np.abs(twist),
                               atol=0.08)


def test_eased_keys_start_and_end_still_and_hold_between(skeleton, poser):
    a = poser.rotations(KeyPose())
    b = poser.rotations(KeyPose(arms={"Right": ArmTarget(wrist=(-20.0, 150.0, 30.0))}))
    m = keys_to_motion(skeleton, [Key(0.0, a, 0.0), Key(1.0, b, 1.0), Key(2.0, b, 0.5)])
    assert m.num_frames == 61
    np.testing.assert_allclose(m.rotations[0], a, atol=1e-9)
    np.testing.assert_allclose(np.abs(m.rotations[30:45]), np.abs(np.broadcast_to(b, m.rotations[30:45].shape)), atol=1e-9)
    step = np.abs(np.diff(m.rotations, axis=0)).max(axis=(1, 2))
    assert step[0] < 0.1 * step.max() and step[29] < 0.1 * step.max()


def test_schedule_stretches_moves_that_would_be_too_fast(poser):
    up = KeyPose(arms={"Left": ArmTarget(upper_dir=(0.0, 1.0, 0.0), fore_dir=(0.0, 1.0, 0.0))})
    m = schedule(poser, [(0.0, 0.05, up)])  # an arm thrown up in 50 ms, as a score may write
    assert max_rotation_step(m) < 10.0
    assert m.duration > 1.0
