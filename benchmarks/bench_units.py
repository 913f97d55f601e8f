"""How retrieved units sit in the generated motion, on 30 s of real speech (the BEAT2 take), with a filmstrip:
units holding the whole body (first), the upper body only with keyed poses holding exactly still (then), and
the upper body with held poses taking a share of the drawn motion (now, ``blending.holds``).

Usage: python benchmarks/bench_units.py [--seeds 3] [--json out.json] [--image docs/images/units_filmstrip.png]
       [--speech WAV]   (another recording in place of the BEAT2 take)

Measures, per variant, over random layouts of library units:
- wrist acceleration p99 inside the units' spans, against the real capture's (the BEAT2 take);
- the lower body's largest acceleration within 5 frames of a unit's start or end, against the composed
  motion's own lower-body p99 (a stance change shows as a jump there);
- the upper body's largest acceleration near the seams, against the training motion's p99;
- how still the keyed units (hand shapes, scores) are: the share of their core frames whose fastest arm or head
  joint turns slower than the capture's 5th percentile, and slower than 5 degrees a second (frozen), beside the
  capture's and the captured (Bandai) units' own shares (and each source's units' own wrist acceleration, as the
  library holds them); and how far their poses move from the keyed ones
  where they hold (the fastest joint's turn, the wrists' distance in the chest's frame, the fingers' largest turn,
  how far the distance between two hands that touch in the keyed pose changes),
  and the upper body's largest acceleration within 5 frames of where a held stretch begins or ends, against the
  composed motion's own upper-body p99 (beside the same frames of the run whose poses hold still).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from gesticulate.audio.decode import decode_audio
from gesticulate.audio.features import audio_features, energy, normalize
from gesticulate.blending.holds import DEFAULT_HOLDS, HoldConfig, hold_joints
from gesticulate.blending.seams import join_seams, seam_frames
from gesticulate.blending.smoothness import joint_accelerations, peak_acceleration_near
from gesticulate.constants import FPS
from gesticulate.diffusion.sampler import Conditions
from gesticulate.evaluation.filmstrip import draw_filmstrip
from gesticulate.importers.catalog import find_takes
from gesticulate.motion.kinematics import forward_kinematics
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import quat_angle, quat_conjugate, quat_multiply, quat_rotate
from gesticulate.paths import BEAT2_TAKE, REPO_ROOT, beat2_take, default_data_root
from gesticulate.pipeline import Synthesizer
from gesticulate.pipeline.compose import generate_around, place_clips
from gesticulate.retrieval.inference import Placement

SECONDS = 30
WRISTS = ("LeftHand", "RightHand")
FROZEN_DEG_S = 5.0
CONTACT_CM = 12.0  # wrists this near each other in the keyed pose touch (palms together, hands clasped)
KEYED = ("authored", "labanotation")  # the library's sources whose units are keyed, not captured
VARIANTS = (  # name, units hold the whole body, held poses
    ("first: units hold the whole body", True, None),
    ("then: upper body, keyed poses hold still", False, None),
    ("now: upper body, held poses take the drawn motion", False, DEFAULT_HOLDS),
)


def layout(synth: Synthesizer, seed: int) -> list[Placement]:
    rng = np.random.default_rng(seed)
    units = synth.library.units
    out: list[Placement] = []
    t = rng.uniform(0.5, 1.5)
    for i in rng.permutation(len(units)):
        u = units[i]
        if t + u.duration > SECONDS - 0.5:
            break
        out.append(Placement(u.id, u.type, t, t + u.duration, 0, "word", 1.0))
        t += u.duration + rng.uniform(0.7, 2.0)
    return out


def compose(synth: Synthesizer, cond: Conditions, placements: list[Placement], seed: int, before: bool,
            holds: HoldConfig | None) -> tuple[Motion, list]:
    gen = synth.generator
    n = SECONDS * int(FPS)
    clips = place_clips(placements, synth.library, gen, n, synth.seams.fade, holds)
    start = gen.seed_features(None)
    rng = np.random.default_rng(seed)
    generated, clips = generate_around(gen, cond, clips, n, start, gen.cfg.sample_steps, rng, whole_body=before)
    return gen.decode_motion(join_seams(gen, cond, generated, clips, start, rng, synth.seams)), clips


def turn_speeds(motion: Motion, joints: list[int]) -> np.ndarray:
    """(T-1,) the fastest of ``joints``' local turns per frame, degrees a second."""
    r = motion.rotations
    return np.degrees(quat_angle(quat_multiply(quat_conjugate(r[:-1]), r[1:])))[:, joints].max(axis=1) * motion.fps


def chest_frame(motion: Motion, joints: list[int]) -> np.ndarray:
    """(T, len(joints), 3) the joints' positions in the chest's (Spine2's) frame, cm."""
    pos, rot = forward_kinematics(motion.skeleton, motion.rotations, motion.root_positions)
    chest = motion.skeleton.index("Spine2")
    rel = pos[:, joints] - pos[:, chest : chest + 1]
    return quat_rotate(quat_conjugate(rot[:, chest : chest + 1]), rel)


def keyed_spans(synth: Synthesizer, clips: list) -> list[tuple[int, int, int, int]]:
    """(core start, core stop, unit frame of the core start, clip start) of each keyed unit."""
    out = []
    for c in clips:
        if synth.library.get(c.placement.unit).source in KEYED:
            a, b = c.core
            out.append((a, min(b, SECONDS * int(FPS) - 1), a - c.start, c.start))
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--json")
    parser.add_argument("--image", default=str(REPO_ROOT / "docs" / "images" / "units_filmstrip.png"))
    parser.add_argument("--share", type=float, default=DEFAULT_HOLDS.share, help="of the drawn motion a held pose takes")
    parser.add_argument("--no-contact", action="store_true", help="arms whose hands touch move as the others (before)")
    parser.add_argument("--speech", help="a recording to use in place of the BEAT2 take (at least 30 s)")
    args = parser.parse_args()
    root = default_data_root()
    synth = Synthesizer.load(threads=2)
    sk = synth.generator.decode_motion(synth.generator.seed_features(None)).skeleton
    upper = sk.subtree(sk.index("Spine"))
    lower = [j for j in range(sk.num_joints) if j not in set(upper)]
    wrists = [sk.index(w) for w in WRISTS]
    audio = decode_audio(Path(args.speech) if args.speech else beat2_take(root, ".wav"))
    wave = audio.samples[: SECONDS * audio.sample_rate]
    raw = audio_features(wave, audio.sample_rate, FPS, SECONDS * int(FPS))
    cond = Conditions(normalize(raw), None, None, 0.0)
    capture = next(t for t in find_takes(root) if t.id == f"beat2-{BEAT2_TAKE}").load()
    capture_wrist_p99 = float(np.percentile(joint_accelerations(capture)[:, wrists], 99))
    bandai = [t.load() for t in find_takes(root) if t.source == "bandai"][::8]
    training_p99 = float(np.percentile(np.concatenate([joint_accelerations(m)[:, upper].ravel() for m in bandai]), 99))
    life = hold_joints(sk)
    fingers = [j for j in range(sk.num_joints) if any(f in sk.names[j] for f in ("Thumb", "Index", "Middle", "Ring", "Pinky"))]
    capture_speed = turn_speeds(capture, life)
    still_bar = float(np.percentile(capture_speed, 5))
    captured_units = np.concatenate([turn_speeds(synth.library.motion(u.id), life) for u in synth.library.units
                                     if u.source == "bandai"])
    own_wrist_acc = {src: np.concatenate([joint_accelerations(synth.library.motion(u.id))[:, wrists].ravel()
                                          for u in synth.library.units if u.source == src])
                     for src in (*KEYED, "bandai")}
    report: dict[str, dict[str, float]] = {
        "references": {
            "still_bar_deg_s (capture's 5th percentile)": still_bar,
            "frozen_share_capture": float(np.mean(capture_speed < FROZEN_DEG_S)),
            "still_share_captured_units": float(np.mean(captured_units < still_bar)),
            "frozen_share_captured_units": float(np.mean(captured_units < FROZEN_DEG_S)),
            **{f"wrist_accel_p99_{src}_units_alone_cm_s2": float(np.percentile(a, 99)) for src, a in own_wrist_acc.items()},
        }
    }
    strip: dict[str, tuple[Motion, list]] = {}
    still_runs: dict[int, Motion] = {}
    def configured(h: HoldConfig | None) -> HoldConfig | None:
        if h is None:
            return None
        h = replace(h, share=args.share)
        return replace(h, contact_cm=0.0, free_cm=1e-9) if args.no_contact else h

    variants = [(n, b, configured(h)) for n, b, h in VARIANTS]
    for name, before, holds in variants:
        wrist, lower_jump, upper_edge, keyed_speed = [], [], [], []
        turn: list[np.ndarray] = []
        wrist_dist: list[np.ndarray] = []
        finger_turn: list[np.ndarray] = []
        contact: list[np.ndarray] = []
        hold_edge: list[float] = []
        hold_edge_still: list[float] = []
        for seed in range(args.seeds):
            motion, clips = compose(synth, cond, layout(synth, seed), seed, before, holds)
            acc = joint_accelerations(motion)
            inside = np.zeros(len(acc), bool)
            for c in clips:
                inside[max(0, c.start - 1) : c.stop - 1] = True
            wrist.append(acc[inside][:, wrists].ravel())
            own_lower = float(np.percentile(acc[:, lower], 99))
            lower_jump += [peak_acceleration_near(motion, [f], joints=lower) / own_lower
                           for c in clips for f in (c.start, c.stop)]
            upper_edge += [peak_acceleration_near(motion, [f], joints=upper) / training_p99 for f in seam_frames(clips)]
            speed = turn_speeds(motion, life)
            spans = keyed_spans(synth, clips)
            keyed_speed += [speed[a:b] for a, b, _, _ in spans]
            if holds is None and not before:
                still_runs[seed] = motion
            elif holds is not None:
                still = still_runs[seed]
                # The wrists where the chest carries them: the two runs' hips and spines differ (the generator draws
                # each its own way), the arms' share is what is measured.
                pos, still_pos = chest_frame(motion, wrists), chest_frame(still, wrists)
                for c in clips:
                    if c.hold is None or synth.library.get(c.placement.unit).source not in KEYED:
                        continue
                    at = c.start + np.flatnonzero(np.any(c.hold > 0, axis=1))  # where a pose holds: the runs differ
                    d = np.degrees(quat_angle(quat_multiply(quat_conjugate(still.rotations[at]), motion.rotations[at])))
                    turn.append(d[:, life].max(axis=1))
                    finger_turn.append(d[:, fingers].max(axis=1))
                    wrist_dist.append(np.linalg.norm(pos[at] - still_pos[at], axis=-1).ravel())
                    # Hands that touch in the keyed pose (palms together): how far their distance changes.
                    apart, apart_still = (np.linalg.norm(p[at, 0] - p[at, 1], axis=-1) for p in (pos, still_pos))
                    contact.append(np.abs(apart - apart_still)[apart_still < CONTACT_CM])
                    # Where a held stretch begins and ends the share ramps: no jump of the arms there.
                    edges = at[np.flatnonzero(np.diff(np.concatenate([[-2], at, [10**9]])) > 1)[:-1]]
                    ends = at[np.flatnonzero(np.diff(np.concatenate([at, [10**9]])) > 1)]
                    for m, out in ((motion, hold_edge), (still, hold_edge_still)):  # the same frames, held still
                        own_upper = float(np.percentile(joint_accelerations(m)[:, upper], 99))
                        out += [peak_acceleration_near(m, [int(f)], joints=upper) / own_upper for f in (*edges, *ends)]
            if seed == 0:
                strip[name] = (motion, clips)
        ks = np.concatenate(keyed_speed)
        row = {
            "wrist_accel_p99_in_units_cm_s2": float(np.percentile(np.concatenate(wrist), 99)),
            "wrist_accel_p99_capture_cm_s2": capture_wrist_p99,
            "lower_body_jump_max_x_own_p99": float(np.max(lower_jump)),
            "lower_body_jump_mean_x_own_p99": float(np.mean(lower_jump)),
            "upper_body_edge_max_x_training_p99": float(np.max(upper_edge)),
            "upper_body_edge_mean_x_training_p99": float(np.mean(upper_edge)),
            "keyed_units_still_share": float(np.mean(ks < still_bar)),
            "keyed_units_frozen_share": float(np.mean(ks < FROZEN_DEG_S)),
        }
        if turn:
            t, wd, ft = np.concatenate(turn), np.concatenate(wrist_dist), np.concatenate(finger_turn)
            row |= {"turn_from_keyed_pose_median_deg": float(np.median(t)), "turn_from_keyed_pose_max_deg": float(t.max()),
                    "wrist_from_keyed_pose_median_cm": float(np.median(wd)),
                    "wrist_from_keyed_pose_p95_cm": float(np.percentile(wd, 95)),
                    "fingers_turn_max_deg": float(ft.max()),
                    "upper_body_at_hold_ends_max_x_own_p99": float(np.max(hold_edge)),
                    "upper_body_at_hold_ends_mean_x_own_p99": float(np.mean(hold_edge)),
                    "hands_in_contact_distance_change_median_cm": float(np.median(np.concatenate(contact))),
                    "hands_in_contact_distance_change_p95_cm": float(np.percentile(np.concatenate(contact), 95)),
                    "upper_body_at_hold_ends_max_x_own_p99_held_still": float(np.max(hold_edge_still)),
                    "upper_body_at_hold_ends_mean_x_own_p99_held_still": float(np.mean(hold_edge_still))}
        report[name] = row
    for name, row in report.items():
        print(name)
        for k, v in row.items():
            print(f"  {k}: {v:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    # The strip starts at seed 0's first keyed unit: where the variants differ most.
    first = next(iter(strip.values()))[1]
    spans = keyed_spans(synth, first)
    start_f = spans[0][3] if spans else (first[0].start if first else 0)
    start_s = max(0.0, start_f / FPS - 0.5)
    marks = [(c.start / FPS, c.stop / FPS, c.placement.type) for c in first]
    draw_filmstrip([(name.split(":")[0], m) for name, (m, _) in strip.items()], Path(args.image), start_s, 8.0,
                   loudness=(energy(raw), FPS), marks=marks)
    print(f"filmstrip: {args.image}")


if __name__ == "__main__":
    main()
