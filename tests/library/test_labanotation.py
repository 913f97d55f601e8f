import numpy as np
import pytest

from gesticulate.library.build import by_meaning, order_key, rounded, with_mirrors
from gesticulate.library.labanotation import (
    NOT_GESTURES,
    TYPES,
    Score,
    direction,
    head_turn,
    is_symmetric,
    key_poses,
    labanotation_drafts,
    read_scores,
    score_side,
)
from gesticulate.library.pose import schedule
from gesticulate.library.quality import max_rotation_step
from gesticulate.library.texts import load_texts
from gesticulate.motion.kinematics import forward_kinematics
from gesticulate.motion.rotations import quat_normalize


def test_directions_and_levels():
    np.testing.assert_allclose(direction("forward", "normal"), [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(direction("left", "high"), [np.sqrt(0.5), np.sqrt(0.5), 0], atol=1e-12)
    np.testing.assert_allclose(direction("right forward", "low"), [-0.5, -np.sqrt(0.5), 0.5], atol=1e-12)
    np.testing.assert_allclose(direction("place", "high"), [0, 1, 0])
    np.testing.assert_allclose(direction("place", "low"), [0, -1, 0])
    pitch, yaw, _ = head_turn("forward", "low")
    assert pitch > 0.3 and yaw == 0.0  # looking down turns about +X
    assert head_turn("left forward", "normal")[1] > 0.3  # turning to the character's left is +Y


def _key(**parts):
    base = {p: {"dur": 0.5, "dir": "place", "lvl": "low"} for p in ("relbow", "rwrist", "lelbow", "lwrist")}
    base["head"] = {"dur": 0.5, "dir": "forward", "lvl": "normal"}
    for p, (d, lvl) in parts.items():
        base[p] = {"dur": 0.5, "dir": d, "lvl": lvl}
    return {"time": 0.0, **base}


def test_sides_and_symmetry():
    one = Score("x", [_key(lelbow=("left", "high"), lwrist=("left", "high"))])
    both = Score("x", [_key(lelbow=("left", "normal"), lwrist=("left", "normal"),
                            relbow=("right", "normal"), rwrist=("right", "normal"))])
    assert score_side(one) == "left" and not is_symmetric(one)
    assert score_side(both) == "both" and is_symmetric(both)


def test_rendered_segments_point_where_the_score_says(skeleton, poser):
    score = Score("x", [_key(), _key(lelbow=("left", "high"), lwrist=("forward", "normal"),
                                     relbow=("forward", "low"), rwrist=("right forward", "high"))])
    score.keyframes[1]["time"] = 0.6
    m = schedule(poser, key_poses(poser, score))
    pos, _ = forward_kinematics(skeleton, m.rotations)
    held = m.num_frames - 1 - round(0.9 * 30)  # before the return to rest
    j = poser.joint
    for side, upper, fore in (("Left", ("left", "high"), ("forward", "normal")),
                              ("Right", ("forward", "low"), ("right forward", "high"))):
        u = pos[held, j[f"{side}ForeArm"]] - pos[held, j[f"{side}Arm"]]
        f = pos[held, j[f"{side}Hand"]] - pos[held, j[f"{side}ForeArm"]]
        assert np.dot(u / np.linalg.norm(u), direction(*upper)) > 0.999
        assert np.dot(f / np.linalg.norm(f), direction(*fore)) > 0.999


@pytest.fixture(scope="module")
def drafts(data_root, skeleton):
    return labanotation_drafts(skeleton, data_root / "labanotation")


def test_all_scores_render_clean_with_a_type(data_root, drafts):
    scores = read_scores(data_root / "labanotation")
    assert len(scores) == 92
    assert {s.name for s in scores} == set(TYPES) | NOT_GESTURES
    assert len(drafts) == 2 * (92 - len(NOT_GESTURES))
    for d in drafts:
        assert np.all(np.isfinite(d.motion.rotations))
        assert max_rotation_step(d.motion) < 15.0, d.origin


def test_hello_raises_the_left_arm(data_root, skeleton, drafts):
    [score] = [s for s in read_scores(data_root / "labanotation") if s.name == "hello"]
    assert score_side(score) == "left"
    hello = [d for d in drafts if d.origin.endswith("/hello.json")]
    pos = hello[0].motion.positions()
    hand = pos[:, skeleton.index("LeftHand"), 1]
    assert hand.max() > pos[0, skeleton.index("Head"), 1]


@pytest.mark.parametrize("name", ["nod", "shake head"])
def test_head_scores_move_only_the_head(skeleton, drafts, name):
    [d] = [d for d in drafts if d.origin.endswith(f"/{name}.json") and "as scored" in d.variant]
    steps = np.abs(np.diff(d.motion.rotations, axis=0)).max(axis=(0, 2))
    moving = {skeleton.names[j] for j in np.flatnonzero(steps > 1e-6)}
    assert moving == {"Neck", "Head"}


def test_hands_aimed_across_the_body_do_not_cross(skeleton, drafts):
    [d] = [d for d in drafts if d.origin.endswith("/thanks.json") and "as scored" in d.variant]
    pos = d.motion.positions()
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        tip = pos[:, skeleton.index(f"{side}HandMiddle3"), 0]
        assert np.all(sign * tip > -3.0), side  # fingertips stay (about) on their own side


def test_rendering_reproduces_the_committed_units(drafts, library):
    committed = [u for u in library.units if u.source == "labanotation"]
    ordered = sorted(by_meaning(with_mirrors(drafts), load_texts()), key=order_key)
    assert len(ordered) == len(committed)
    for d, u in zip(ordered, committed, strict=True):
        assert (d.type, d.origin, d.variant, d.side) == (u.type, u.origin, u.variant, u.side)
        stored = library.rotations[u.offset : u.offset + u.frames]
        assert np.array_equal(quat_normalize(rounded(d.motion).rotations).astype(np.float16), stored), u.id
