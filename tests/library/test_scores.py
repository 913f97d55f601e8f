import itertools

import numpy as np
import pytest

from gesticulate.library.pose import schedule
from gesticulate.library.quality import is_clean
from gesticulate.library.scores import SCORES, VARIANTS, perform, score_drafts
from gesticulate.library.texts import load_texts
from gesticulate.motion.kinematics import forward_kinematics

BY_NAME = {s.name: s for s in SCORES}


def _positions(skeleton, poser, name, variant=0):
    m = schedule(poser, perform(BY_NAME[name], VARIANTS[variant]))
    pos, _ = forward_kinematics(skeleton, m.rotations, m.root_positions)
    return pos, m


def test_scores_are_types_of_the_library_and_clean(skeleton):
    texts = load_texts()
    drafts = score_drafts(skeleton)
    assert {d.type for d in drafts} <= set(texts.types)
    assert all(is_clean(d.motion) for d in drafts)
    by_type: dict[str, list] = {}
    for d in drafts:
        by_type.setdefault(d.type, []).append(d.motion)
    for kind, motions in by_type.items():
        assert len(motions) >= 2, kind
        for a, b in itertools.pairwise(motions):
            assert a.num_frames != b.num_frames or not np.allclose(a.rotations, b.rotations, atol=1e-3), kind


def _wrist(skeleton, pos, side="Right"):
    return pos[:, skeleton.index(f"{side}Hand")]


@pytest.mark.parametrize(("name", "axis", "sign"), [("palm_up_rises", 1, 1), ("palm_down_sinks", 1, -1),
                                                    ("forward_along_time_line", 2, 1), ("over_the_shoulder", 2, -1)])
def test_moves_go_where_their_meaning_says(skeleton, poser, name, axis, sign):
    pos, m = _positions(skeleton, poser, name)
    w = _wrist(skeleton, pos)
    n = m.num_frames
    early, late = w[int(0.3 * n), axis], w[int(0.62 * n), axis]
    assert sign * (late - early) > 8.0


def test_together_closes_and_apart_opens_the_hands(skeleton, poser):
    for name, sign in (("hands_meet", -1), ("hands_part", 1)):
        pos, m = _positions(skeleton, poser, name)
        gap = np.linalg.norm(_wrist(skeleton, pos) - _wrist(skeleton, pos, "Left"), axis=1)
        n = m.num_frames
        assert sign * (gap[int(0.6 * n)] - gap[int(0.3 * n)]) > 15.0, name


def test_contact_gestures_touch_the_same_spot_in_every_variant(skeleton, poser):
    tips = []
    for v in (0, 1):
        pos, m = _positions(skeleton, poser, "index_to_lips", v)
        tips.append(pos[m.num_frames // 2, skeleton.index("RightHandIndex3")])
    np.testing.assert_allclose(tips[0], tips[1], atol=0.5)
    head = pos[m.num_frames // 2, skeleton.index("Head")]
    assert abs(tips[0][0] - head[0]) < 4.0 and 0.0 < tips[0][2] - head[2] < 16.0


def test_a_shrug_lifts_the_shoulders(skeleton, poser):
    pos, _m = _positions(skeleton, poser, "shrug_palms_up")
    arm = pos[:, skeleton.index("RightArm"), 1]
    assert arm.max() - arm[0] > 3.0 and abs(arm[-1] - arm[0]) < 1e-6


def test_symmetric_scores_mirror_the_hands(skeleton, poser):
    pos, _m = _positions(skeleton, poser, "both_palms_push")
    r, lft = _wrist(skeleton, pos), _wrist(skeleton, pos, "Left")
    np.testing.assert_allclose(r[:, 0], -lft[:, 0], atol=0.5)
    np.testing.assert_allclose(r[:, 1:], lft[:, 1:], atol=0.5)
