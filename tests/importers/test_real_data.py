"""Retargeting the real takes in ../shared/data (skipped where that folder is absent)."""

import numpy as np
import pytest

from gesticulate.evaluation.retarget_fidelity import check_all, retarget_take
from gesticulate.importers.catalog import find_takes
from gesticulate.motion.rotations import quat_angle, quat_conjugate, quat_multiply


@pytest.fixture(scope="module")
def fidelity(data_root):
    return check_all(data_root)


def test_every_take_is_found(data_root):
    takes = find_takes(data_root)
    assert sum(t.source == "bandai" for t in takes) == 384
    assert sum(t.source == "beat2" for t in takes) == 1


def test_every_take_keeps_its_bone_directions(fidelity):
    worst = min(fidelity, key=lambda r: r.mean_cosine)
    assert worst.mean_cosine >= 0.99, worst


def _take(data_root, take_id):
    return next(t for t in find_takes(data_root) if t.id == take_id)


def test_bandai_take_is_upright_grounded_30fps_with_relaxed_fingers(data_root):
    motion, _, _ = retarget_take(_take(data_root, "bandai-dataset-1_bow_normal_001"))
    assert motion.fps == 30.0
    pos = motion.positions()
    sk = motion.skeleton
    head, hips = pos[0, sk.index("Head")], pos[0, sk.index("Hips")]
    assert head[1] - hips[1] > 45, "standing upright at the start"
    feet = pos[:, [sk.index("LeftToeBase"), sk.index("RightToeBase")], 1]
    assert abs(np.percentile(feet.min(axis=1), 5) - sk.rest_positions()[sk.index("LeftToeBase"), 1]) < 1.0
    # The character faces +Z: toes in front of the ankles.
    assert pos[0, sk.index("LeftToeBase"), 2] > pos[0, sk.index("LeftFoot"), 2]
    # Fingers the source lacks are curled a little, not flat.
    curl = quat_angle(motion.rotations[0, sk.index("LeftHandMiddle2")])
    assert np.degrees(curl) > 10


def test_beat2_take_keeps_its_length_and_moves_its_fingers(data_root):
    motion, _pose, _ = retarget_take(_take(data_root, "beat2-2_scott_0_1_1"))
    assert motion.num_frames == 1906 and motion.fps == 30.0
    sk = motion.skeleton
    j = sk.index("RightHandIndex2")
    step = quat_angle(quat_multiply(quat_conjugate(motion.rotations[:-1, j]), motion.rotations[1:, j]))
    assert np.degrees(step.sum()) > 90, "finger joints carry the capture's motion"
    assert np.all(np.isfinite(motion.rotations))


@pytest.mark.parametrize("take_id", ["bandai-dataset-1_bow_normal_001", "bandai-dataset-2_wave-right-hand_normal_001",
                                     "beat2-2_scott_0_1_1"])
def test_head_and_hands_are_oriented_like_a_person(data_root, take_id):
    from gesticulate.motion.kinematics import forward_kinematics
    from gesticulate.motion.rotations import quat_rotate

    motion, _, _ = retarget_take(_take(data_root, take_id))
    sk = motion.skeleton
    _, glob = forward_kinematics(sk, motion.rotations[:1], motion.root_positions[:1])
    head = glob[0, sk.index("Head")]
    assert quat_rotate(head, np.array([0.0, 1.0, 0.0]))[1] > 0.8, "head upright at the start"
    assert quat_rotate(head, np.array([0.0, 0.0, 1.0]))[2] > 0.7, "face forward at the start"
    # Bandai takes start calm, arms down; the BEAT2 speaker starts with a hand raised.
    sides = (("Left", 1.0), ("Right", -1.0)) if take_id.startswith("bandai") else (("Left", 1.0),)
    for side, out in sides:
        hand = glob[0, sk.index(f"{side}Hand")]
        # Arms hang at the sides: the back of the hand (rest +Y) faces outwards, not forwards.
        assert out * quat_rotate(hand, np.array([0.0, 1.0, 0.0]))[0] > 0.3, f"{side} palm faces the body"
