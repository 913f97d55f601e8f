"""Composition: retrieved units held on the timeline, smooth seams (eq. 25 + 26), units visible at their anchors."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gesticulate.audio.decode import DecodedAudio
from gesticulate.audio.features import audio_features, normalize
from gesticulate.blending.clips import known_frames
from gesticulate.blending.seams import SeamConfig, join_seams, seam_frames
from gesticulate.blending.smoothness import joint_accelerations, peak_acceleration_near, reference_acceleration
from gesticulate.diffusion.representation import joint_channels, upper_body_channels
from gesticulate.diffusion.sampler import Conditions
from gesticulate.importers.catalog import find_takes
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import quat_angle, quat_conjugate, quat_heading, quat_multiply
from gesticulate.pipeline import Synthesizer
from gesticulate.pipeline.compose import generate_around, keep_torso_lean, place_clips
from gesticulate.retrieval.inference import Placement
from gesticulate.skeleton import canonical_skeleton

SECONDS = 30


def layout(synthesizer: Synthesizer, seed: int) -> list[Placement]:
    """Random library units, one after another with 0.7-2 s of generated motion between them."""
    rng = np.random.default_rng(seed)
    units = synthesizer.library.units
    out: list[Placement] = []
    t = rng.uniform(0.3, 1.5)
    for i in rng.permutation(len(units)):
        u = units[i]
        if t + u.duration > SECONDS - 0.5:
            break
        out.append(Placement(u.id, u.type, t, t + u.duration, 0, "word", 1.0))
        t += u.duration + rng.uniform(0.7, 2.0)
    return out


def to_motion(synthesizer: Synthesizer, feats: np.ndarray) -> Motion:
    return synthesizer.generator.decode_motion(feats)


@pytest.fixture(scope="module")
def conditions(speech: DecodedAudio) -> Conditions:
    wave = np.tile(speech.samples, int(np.ceil(SECONDS / speech.duration)))[: SECONDS * 16000]
    return Conditions(normalize(audio_features(wave, 16000, 30.0, SECONDS * 30)), None, None, 0.0)


@pytest.fixture(scope="module")
def training_p99(data_root: Path) -> float:
    """99th percentile of joint accelerations in the generator's training motion (every 4th Bandai take + BEAT2)."""
    takes = find_takes(data_root)
    return reference_acceleration([t.load() for t in takes[::4]])


@pytest.fixture(scope="module")
def composed(synthesizer: Synthesizer, conditions: Conditions) -> list[dict[str, object]]:
    gen = synthesizer.generator
    runs = []
    for seed in range(3):
        n = SECONDS * 30
        clips = place_clips(layout(synthesizer, seed), synthesizer.library, gen, n, 8)
        start = gen.seed_features(None)
        rng = np.random.default_rng(seed)
        generated, clips = generate_around(gen, conditions, clips, n, start, 20, rng)
        runs.append({
            "clips": clips,
            "generated": generated,
            "resampled": join_seams(gen, conditions, generated, clips, start, rng),
            "crossfade": join_seams(gen, conditions, generated, clips, start, rng, SeamConfig(resample=False)),
        })
    return runs


def test_seams_are_as_smooth_as_the_training_motion(
    synthesizer: Synthesizer, composed: list[dict[str, object]], training_p99: float,
) -> None:
    peaks = {"resampled": [], "crossfade": []}
    for run in composed:
        seams = seam_frames(run["clips"])  # type: ignore[arg-type]
        for key in peaks:
            motion = to_motion(synthesizer, run[key])  # type: ignore[arg-type]
            peaks[key] += [peak_acceleration_near(motion, [s]) / training_p99 for s in seams]
    resampled, crossfade = np.array(peaks["resampled"]), np.array(peaks["crossfade"])
    assert len(resampled) >= 20
    print(f"seams: {len(resampled)}; peak / training p99: resampled max {resampled.max():.2f} "
          f"p90 {np.percentile(resampled, 90):.2f} mean {resampled.mean():.2f}, cross-fade alone max {crossfade.max():.2f} "
          f"p90 {np.percentile(crossfade, 90):.2f} mean {crossfade.mean():.2f}")
    assert resampled.max() <= 2.0
    # Cross-fade alone leaves the rough seams rougher (the worst and the 90th percentile); the typical seam is about
    # as smooth either way (means 0.60 and 0.56 with the quicker Labanotation units, 0.52 and 0.53 before them).
    assert crossfade.max() > resampled.max() and np.percentile(crossfade, 90) > np.percentile(resampled, 90)


def test_each_unit_shows_at_its_one_third_point(synthesizer: Synthesizer, composed: list[dict[str, object]]) -> None:
    sk = canonical_skeleton()
    upper = sk.subtree(sk.index("Spine"))
    for run in composed:
        motion = to_motion(synthesizer, run["resampled"])  # type: ignore[arg-type]
        for clip in run["clips"]:  # type: ignore[attr-defined]
            unit = to_motion(synthesizer, clip.features)
            k = clip.third - clip.start
            angles = quat_angle(quat_multiply(quat_conjugate(motion.rotations[clip.third]), unit.rotations[k]))
            assert np.degrees(angles[upper].max()) < 0.5, clip.placement.unit


def test_units_leave_the_stance_to_the_generated_motion(
    synthesizer: Synthesizer, composed: list[dict[str, object]],
) -> None:
    """Legs and root do not jump where a unit starts or ends: no more than the generated motion's own p99 there."""
    sk = canonical_skeleton()
    lower = [j for j in range(sk.num_joints) if j not in set(sk.subtree(sk.index("Spine")))]
    peaks, own = [], []
    for run in composed:
        motion = to_motion(synthesizer, run["resampled"])  # type: ignore[arg-type]
        acc = joint_accelerations(motion)[:, lower]
        own.append(acc.ravel())
        peaks += [peak_acceleration_near(motion, [s], joints=lower) for s in seam_frames(run["clips"])]  # type: ignore[arg-type]
    p99 = float(np.percentile(np.concatenate(own), 99))
    print(f"lower body near {len(peaks)} seams: max {max(peaks) / p99:.2f}x, mean {np.mean(peaks) / p99:.2f}x "
          "the composed motion's own lower-body p99")
    assert max(peaks) <= 1.5 * p99 and np.mean(peaks) <= 0.8 * p99  # whole-body units: 3.9x and 1.3x (bench_units)


def test_clips_are_cut_to_the_timeline(synthesizer: Synthesizer) -> None:
    u = synthesizer.library.units[0]
    n = 60
    clips = place_clips([Placement(u.id, u.type, -0.5, u.duration - 0.5, 0, "w", 1.0),
                         Placement(u.id, u.type, 1.9, 1.9 + u.duration, 0, "w", 1.0)], synthesizer.library,
                        synthesizer.generator, n, 8)
    assert clips[0].start == 0 and clips[0].fade_in > 0  # it fades in from the seed pose
    assert all(c.stop <= n for c in clips)
    assert all(c.fade_out == 0 for c in clips if c.stop == n)


def test_generation_keeps_known_frames_exactly(synthesizer: Synthesizer, conditions: Conditions) -> None:
    n = 300
    clips = place_clips(layout(synthesizer, 7), synthesizer.library, synthesizer.generator, n, 8)
    clips = [dataclasses.replace(c, fade_in=0, fade_out=0) for c in clips if c.stop <= n]
    known, mask = known_frames(clips, n, synthesizer.generator.feature_dim)
    assert mask.any()
    out, _ = generate_around(synthesizer.generator, conditions, clips, n, None, 8, np.random.default_rng(0), whole_body=True)
    np.testing.assert_allclose(out[mask], known[mask], atol=1e-5)
    sk = canonical_skeleton()
    upper = upper_body_channels(sk)
    upper[joint_channels(sk.index("Spine"))] = False  # the spine is turned to keep the unit's lean (tested below)
    out, adopted = generate_around(synthesizer.generator, conditions, clips, n, None, 8, np.random.default_rng(0))
    np.testing.assert_allclose(out[mask][:, upper], known[mask][:, upper], atol=1e-5)
    lower = ~upper_body_channels(sk)
    for c in adopted:  # the clips now carry the generated legs, hips and root path over their span
        np.testing.assert_array_equal(c.features[:, lower], out[c.start : c.stop, lower])


def test_a_unit_keeps_its_torso_lean_over_the_generated_hips(synthesizer: Synthesizer, conditions: Conditions) -> None:
    gen = synthesizer.generator
    u = next(u for u in synthesizer.library.units if u.source == "bandai")
    (clip,) = place_clips([Placement(u.id, u.type, 1.0, 1.0 + u.duration, 0, "w", 1.0)], synthesizer.library, gen, 300, 8)
    generated, _ = generate_around(gen, conditions, [], 300, None, 4, np.random.default_rng(0))
    out, (turned,) = keep_torso_lean(gen, generated, [clip])
    sk = canonical_skeleton()
    hips, spine = sk.index("Hips"), sk.index("Spine")

    def torso(h: np.ndarray, s: np.ndarray) -> np.ndarray:
        """The spine's world orientation relative to the body's heading."""
        return quat_multiply(quat_conjugate(quat_heading(h)), quat_multiply(h, s))

    span = slice(clip.start, clip.stop)
    want = torso(gen.joint_rotation(clip.features, hips), gen.joint_rotation(clip.features, spine))
    got = torso(gen.joint_rotation(generated[span], hips), gen.joint_rotation(turned.features, spine))
    assert np.degrees(quat_angle(quat_multiply(quat_conjugate(want), got))).max() < 0.5
    a, b = clip.core
    sl = joint_channels(spine)
    np.testing.assert_allclose(out[a:b, sl], turned.features[a - clip.start : b - clip.start, sl], atol=1e-6)
    others = np.ones(out.shape[1], bool)
    others[sl] = False
    np.testing.assert_array_equal(out[:, others], generated[:, others])  # only the units' spines turn
