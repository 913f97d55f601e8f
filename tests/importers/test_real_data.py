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
