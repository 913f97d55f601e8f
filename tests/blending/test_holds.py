"""Held keyed poses: found where a unit stops, freed for the generator there, then given a capped share of its motion."""

import numpy as np
import pytest

from gesticulate.blending.clips import Clip, known_frames
from gesticulate.blending.holds import (
    DEFAULT_HOLDS,
    HOLD_JOINTS,
    MAX_TURN_DEG,
    enliven_holds,
    hold_channels,
    hold_joints,
    hold_weights,
)
from gesticulate.diffusion.representation import joint_channels, upper_body_channels
from gesticulate.diffusion.sampler import Generator
from gesticulate.library.pose import ArmTarget, Key, KeyPose, Poser, keys_to_motion
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import axis_angle_to_quat, quat_angle, quat_conjugate, quat_multiply
from gesticulate.retrieval.inference import Placement
from gesticulate.skeleton import canonical_skeleton
from tests.conftest import smooth_motion

FPS = 30.0


@pytest.fixture(scope="module")
def generator() -> Generator:
    return Generator.load()


def _raise_hold_lower(arms: dict[str, ArmTarget] | None = None) -> Motion:
    """Rest, raise the right hand (or ``arms``) over 0.6 s, hold 2 s, lower over 0.6 s: a keyed unit, 3.4 s."""
    sk = canonical_skeleton()
    poser = Poser(sk)
    rest = poser.rotations(KeyPose())
    up = poser.rotations(KeyPose(arms=arms or {"Right": ArmTarget(wrist=(-20.0, 135.0, 30.0))}))
    keys = [Key(0.0, rest, 0.0), Key(0.2, rest, 0.2), Key(0.8, up, 0.6), Key(2.8, up, 0.0), Key(3.4, rest, 0.6)]
    return keys_to_motion(sk, keys)


def _clip(features: np.ndarray, start: int, hold: np.ndarray | None, fade: int = 8) -> Clip:
    p = Placement("u", "T", start / FPS, (start + len(features)) / FPS, 0, "w", 1.0)
    return Clip(p, start, features, fade, fade, hold)


def test_a_keyed_hold_is_found_and_its_moves_are_not() -> None:
    motion = _raise_hold_lower()
    n = motion.num_frames
    weights = hold_weights(motion, (8, n - 8))
    assert weights.shape == (n, len(HOLD_JOINTS))
    np.testing.assert_allclose(weights, weights[:, :1].repeat(len(HOLD_JOINTS), 1))  # no hand touches anything
    w = weights[:, 0]
    hold = slice(round(1.3 * FPS), round(2.3 * FPS))  # the middle of the 2 s hold
    assert np.all(w[hold] > 0.9 * DEFAULT_HOLDS.share), "the middle of the hold takes the full share"
    assert w.max() <= DEFAULT_HOLDS.share + 1e-6
    assert np.all(w[round(0.5 * FPS)] == 0) and np.all(w[round(3.1 * FPS)] == 0), "the middle of a move is not held"
    assert np.all(w[:8] == 0) and np.all(w[n - 8 :] == 0), "nothing outside the span (the cross-faded ends)"
    assert np.abs(np.diff(w)).max() < 0.2 * DEFAULT_HOLDS.share, "the share rises and falls, it never steps"


def test_captured_motion_is_never_held() -> None:
    motion = smooth_motion(canonical_skeleton(), frames=300, amplitude=0.6)
    assert not np.any(hold_weights(motion, (0, 300)))


def test_an_arm_whose_hand_touches_the_other_holds_still_while_the_head_moves() -> None:
    palms = {"Right": ArmTarget(wrist=(-1.5, 120.0, 32.0)), "Left": ArmTarget(wrist=(1.5, 120.0, 32.0))}
    motion = _raise_hold_lower(palms)
    weights = hold_weights(motion, (8, motion.num_frames - 8))
    hold = slice(round(1.3 * FPS), round(2.3 * FPS))
    head = HOLD_JOINTS.index("Head")
    arms = [i for i, name in enumerate(HOLD_JOINTS) if name.endswith(("Shoulder", "Arm", "Hand"))]
    assert np.all(weights[hold, head] > 0.9 * DEFAULT_HOLDS.share)
    np.testing.assert_array_equal(weights[hold][:, arms], 0.0)


def test_known_frames_leave_the_held_joints_to_the_generator_only_where_a_pose_holds(generator: Generator) -> None:
    sk = canonical_skeleton()
    dim = generator.feature_dim
    hold = np.zeros((40, len(HOLD_JOINTS)), np.float32)
    hold[15:25, 1] = 0.2  # the head only: the channels of every held joint are freed on those frames
    clip = _clip(np.zeros((40, dim), np.float32), 10, hold)
    upper, free = upper_body_channels(sk), hold_channels(sk)
    _, mask = known_frames([clip], 80, dim, upper, free)
    np.testing.assert_array_equal(mask[25:35], np.broadcast_to(upper & ~free, (10, dim)))
    np.testing.assert_array_equal(mask[18:25], np.broadcast_to(upper, (7, dim)))
    np.testing.assert_array_equal(mask[35:42], np.broadcast_to(upper, (7, dim)))
    assert not mask[:18].any() and not mask[42:].any(), "the core only (clip frames 10-50, fades of 8)"
    _, whole = known_frames([clip], 80, dim, None, free)
    assert whole.ndim == 1 and whole[18:42].all(), "a unit holding the whole body holds it all"


def test_a_held_pose_takes_a_capped_share_of_the_drawn_turn_and_keeps_its_fingers(generator: Generator) -> None:
    sk = canonical_skeleton()
    motion = _raise_hold_lower()
    feats = generator.encode_motion(motion)
    n = len(feats)
    weights = hold_weights(motion, (8, n - 8))
    w = weights[:, HOLD_JOINTS.index("RightArm")]
    start = 20
    timeline = np.zeros((start + n + 20, generator.feature_dim), np.float32)
    timeline[start : start + n] = feats
    # The drawn arm turns away from the pose, 0 to 60 degrees about one axis over the clip.
    arm = sk.index("RightArm")
    angle = np.radians(np.linspace(0.0, 60.0, n))[:, None]
    drawn_q = quat_multiply(generator.joint_rotation(feats, arm), axis_angle_to_quat(angle * np.array([0.0, 0.0, 1.0])))
    timeline[start : start + n] = generator.with_joint_rotation(feats, arm, drawn_q)
    out, (clip,) = enliven_holds(generator, timeline, [_clip(feats, start, weights)], sk)

    turn = np.degrees(quat_angle(quat_multiply(quat_conjugate(generator.joint_rotation(feats, arm)),
                                               generator.joint_rotation(clip.features, arm))))
    assert turn.max() <= MAX_TURN_DEG + 1e-3
    assert turn[w > 0.9 * DEFAULT_HOLDS.share].min() > 1.0, "the held arm moves"
    np.testing.assert_allclose(turn[w == 0], 0.0, atol=1e-3)
    first = int(np.flatnonzero(w > 0)[0])
    for k in (first + 6, first + 12, first + 30):  # the share of the turn since the hold began, softly capped
        since = np.degrees(angle[k, 0] - angle[first, 0])
        assert turn[k] == pytest.approx(MAX_TURN_DEG * np.tanh(w[k] * since / MAX_TURN_DEG), rel=0.02)
    others = np.ones(generator.feature_dim, bool)
    for j in hold_joints(sk):
        others[joint_channels(j)] = False
    np.testing.assert_array_equal(clip.features[:, others], feats[:, others])  # fingers, spine, legs: the unit's
    np.testing.assert_array_equal(out[start : start + n][w > 0], clip.features[w > 0])
    np.testing.assert_array_equal(out[: start], timeline[: start])
