import numpy as np
import pytest

from gesticulate.library.authored import SPECS, VARIANTS, authored_drafts, perform
from gesticulate.library.handshapes import EXTENDED
from gesticulate.library.pose import KeyPose, schedule
from gesticulate.library.quality import max_rotation_step
from gesticulate.motion.kinematics import forward_kinematics
from gesticulate.motion.rotations import quat_rotate
from tests.library.test_handshapes import fingertips

SPEC = {s.type: s for s in SPECS}


def _held(poser, kind):
    """Local rotations at the middle of the hold, and the motion."""
    m = schedule(poser, perform(SPEC[kind], VARIANTS[0]))
    return m.rotations[m.num_frames // 3], m


@pytest.mark.parametrize("kind", ["FINGERS_ONE", "FINGERS_TWO", "FINGERS_THREE", "FINGERS_FOUR", "FINGERS_FIVE", "VICTORY"])
def test_counting_shows_the_right_fingers_pointing_up(skeleton, poser, kind):
    rot, _ = _held(poser, kind)
    tips, wrist = fingertips(skeleton, rot)
    up = {f for f in ("Index", "Middle", "Ring", "Pinky") if tips[f][1] - wrist[1] > 14.0}
    assert up == EXTENDED[SPEC[kind].shape] - {"Thumb"}


def test_thumbs_point_up_and_down(skeleton, poser):
    for kind, sign in (("THUMBS_UP", 1.0), ("THUMBS_DOWN", -1.0)):
        rot, _ = _held(poser, kind)
        pos, glob = forward_kinematics(skeleton, rot)
        t1, t3 = skeleton.index("RightHandThumb1"), skeleton.index("RightHandThumb3")
        tip = pos[t3] + quat_rotate(glob[t3], skeleton.end_sites[t3])
        d = tip - pos[t1]
        assert sign * d[1] > 0.8 * np.linalg.norm(d), kind


def _index_direction(skeleton, rot):
    pos, glob = forward_kinematics(skeleton, rot)
    i1, i3 = skeleton.index("RightHandIndex1"), skeleton.index("RightHandIndex3")
    d = pos[i3] + quat_rotate(glob[i3], skeleton.end_sites[i3]) - pos[i1]
    return d / np.linalg.norm(d), pos


def test_pointing_at_the_listener_up_and_at_oneself(skeleton, poser):
    d, _ = _index_direction(skeleton, _held(poser, "POINT_LISTENER")[0])
    assert d[2] > 0.9
    d, _ = _index_direction(skeleton, _held(poser, "POINT_UP")[0])
    assert d[1] > 0.9
    d, pos = _index_direction(skeleton, _held(poser, "POINT_SELF")[0])
    chest = pos[skeleton.index("Spine2")]
    tip = pos[skeleton.index("RightHandIndex3")]
    assert d[2] < -0.7 and np.dot(chest - tip, d) > 0.0


def test_gestures_rise_from_rest_and_return(poser):
    rest = poser.rotations(KeyPose())
    for kind in ("FIST", "OPEN_PALMS", "A_LITTLE_BIT"):
        _, m = _held(poser, kind)
        np.testing.assert_allclose(np.abs(m.rotations[0]), np.abs(rest), atol=1e-9)
        np.testing.assert_allclose(np.abs(m.rotations[-1]), np.abs(rest), atol=1e-9)
        assert 2.0 < m.duration < 5.0


def test_every_type_has_variants_that_differ_in_tempo(skeleton):
    drafts = authored_drafts(skeleton)
    by_type: dict[str, list] = {}
    for d in drafts:
        by_type.setdefault(d.type, []).append(d)
    assert set(by_type) == set(SPEC)
    for kind, ds in by_type.items():
        assert len(ds) >= 2
        assert len({d.motion.num_frames for d in ds}) >= 2, kind
        assert all(max_rotation_step(d.motion) < 15.0 for d in ds), kind
