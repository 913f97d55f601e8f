"""The idle motion: the generator's own, calm, never a T-pose, and the shipped file is what `gesticulate idle` draws."""

from __future__ import annotations

import numpy as np

from gesticulate.pipeline import Synthesizer
from gesticulate.pipeline.idle import IDLE_FILE, IdleConfig, load_idle, make_idle


def test_the_shipped_idle_motion_is_what_the_command_draws(synthesizer: Synthesizer) -> None:
    shipped = load_idle(IDLE_FILE)
    drawn = make_idle(synthesizer.generator, synthesizer.encoder, IdleConfig())
    assert shipped.num_frames == drawn.num_frames == round(IdleConfig().seconds * 30)
    # float16 storage; the same onnx model and seed draw the same motion.
    np.testing.assert_allclose(np.abs(np.sum(shipped.rotations * drawn.rotations, axis=-1)), 1.0, atol=2e-3)
    # The root's x and z are its per-frame steps summed: a few thousandths of a centimetre per frame
    # between numpy / onnxruntime builds add up to most of a centimetre over the loop, so its steps
    # are compared, and its height, which is not summed.
    np.testing.assert_allclose(np.diff(shipped.root_positions, axis=0), np.diff(drawn.root_positions, axis=0), atol=0.01)
    np.testing.assert_allclose(shipped.root_positions[:, 1], drawn.root_positions[:, 1], atol=0.05)


def test_idle_stands_with_its_arms_down() -> None:
    m = load_idle(IDLE_FILE)
    sk = m.skeleton
    pos = m.positions()
    hands = pos[:, [sk.index("LeftHand"), sk.index("RightHand")], 1]
    shoulders = pos[:, [sk.index("LeftArm"), sk.index("RightArm")], 1]
    drop = shoulders - hands
    assert not ((drop < 10).all(axis=1)).any()  # never both hands up at shoulder height, as in a T-pose
    assert (drop.mean(axis=0) > 15).all()
    hips = pos[:, 0]
    assert np.ptp(hips[:, [0, 2]], axis=0).max() < 40  # it stays where it stands
