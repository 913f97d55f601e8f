"""How retrieved units sit in the generated motion: units holding the whole body (before) against the
upper body only (now), on 30 s of real speech (the BEAT2 take), with a filmstrip.

Usage: python benchmarks/bench_units.py [--seeds 3] [--json out.json] [--image docs/images/units_filmstrip.png]

Measures, per variant, over random layouts of library units:
- wrist acceleration p99 inside the units' spans, against the real capture's (the BEAT2 take);
- the lower body's largest acceleration within 5 frames of a unit's start or end, against the composed
  motion's own lower-body p99 (a stance change shows as a jump there);
- the upper body's largest acceleration near the seams, against the training motion's p99.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from gesticulate.audio.decode import decode_audio
from gesticulate.audio.features import audio_features, energy, normalize
from gesticulate.blending.seams import join_seams, seam_frames
from gesticulate.blending.smoothness import joint_accelerations, peak_acceleration_near
from gesticulate.constants import FPS
from gesticulate.diffusion.sampler import Conditions
from gesticulate.evaluation.filmstrip import draw_filmstrip
from gesticulate.importers.catalog import find_takes
from gesticulate.motion.motion import Motion
from gesticulate.paths import BEAT2_TAKE, REPO_ROOT, beat2_take, default_data_root
from gesticulate.pipeline import Synthesizer
from gesticulate.pipeline.compose import generate_around, place_clips
from gesticulate.retrieval.inference import Placement

SECONDS = 30
WRISTS = ("LeftHand", "RightHand")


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


def compose(synth: Synthesizer, cond: Conditions, placements: list[Placement], seed: int, before: bool) -> tuple[Motion, list]:
    gen = synth.generator
    n = SECONDS * int(FPS)
    clips = place_clips(placements, synth.library, gen, n, synth.seams.fade)
    start = gen.seed_features(None)
    rng = np.random.default_rng(seed)
    generated, clips = generate_around(gen, cond, clips, n, start, gen.cfg.sample_steps, rng, whole_body=before)
    return gen.decode_motion(join_seams(gen, cond, generated, clips, start, rng, synth.seams)), clips


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--json")
    parser.add_argument("--image", default=str(REPO_ROOT / "docs" / "images" / "units_filmstrip.png"))
    args = parser.parse_args()
    root = default_data_root()
    synth = Synthesizer.load(threads=2)
    sk = synth.generator.decode_motion(synth.generator.seed_features(None)).skeleton
    upper = sk.subtree(sk.index("Spine"))
    lower = [j for j in range(sk.num_joints) if j not in set(upper)]
    wrists = [sk.index(w) for w in WRISTS]
    audio = decode_audio(beat2_take(root, ".wav"))
    wave = audio.samples[: SECONDS * audio.sample_rate]
    raw = audio_features(wave, audio.sample_rate, FPS, SECONDS * int(FPS))
    cond = Conditions(normalize(raw), None, None, 0.0)
    capture = next(t for t in find_takes(root) if t.id == f"beat2-{BEAT2_TAKE}").load()
    capture_wrist_p99 = float(np.percentile(joint_accelerations(capture)[:, wrists], 99))
    bandai = [t.load() for t in find_takes(root) if t.source == "bandai"][::8]
    training_p99 = float(np.percentile(np.concatenate([joint_accelerations(m)[:, upper].ravel() for m in bandai]), 99))
    report: dict[str, dict[str, float]] = {}
    strip: dict[str, tuple[Motion, list]] = {}
    for name, before in (("before: units hold the whole body", True), ("now: units hold the upper body", False)):
        wrist, lower_jump, upper_edge = [], [], []
        for seed in range(args.seeds):
            motion, clips = compose(synth, cond, layout(synth, seed), seed, before)
            acc = joint_accelerations(motion)
            inside = np.zeros(len(acc), bool)
            for c in clips:
                inside[max(0, c.start - 1) : c.stop - 1] = True
            wrist.append(acc[inside][:, wrists].ravel())
            own_lower = float(np.percentile(acc[:, lower], 99))
            lower_jump += [peak_acceleration_near(motion, [f], joints=lower) / own_lower
                           for c in clips for f in (c.start, c.stop)]
            upper_edge += [peak_acceleration_near(motion, [f], joints=upper) / training_p99 for f in seam_frames(clips)]
            if seed == 0:
                strip[name] = (motion, clips)
        report[name] = {
            "wrist_accel_p99_in_units_cm_s2": float(np.percentile(np.concatenate(wrist), 99)),
            "wrist_accel_p99_capture_cm_s2": capture_wrist_p99,
            "lower_body_jump_max_x_own_p99": float(np.max(lower_jump)),
            "lower_body_jump_mean_x_own_p99": float(np.mean(lower_jump)),
            "upper_body_edge_max_x_training_p99": float(np.max(upper_edge)),
            "upper_body_edge_mean_x_training_p99": float(np.mean(upper_edge)),
        }
    for name, row in report.items():
        print(name)
        for k, v in row.items():
            print(f"  {k}: {v:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    first = next(iter(strip.values()))[1]
    start_s = max(0.0, first[0].start / FPS - 0.5) if first else 0.0
    marks = [(c.start / FPS, c.stop / FPS, c.placement.type) for c in first]
    draw_filmstrip([(name.split(":")[0], m) for name, (m, _) in strip.items()], Path(args.image), start_s, 8.0,
                   loudness=(energy(raw), FPS), marks=marks)
    print(f"filmstrip: {args.image}")


if __name__ == "__main__":
    main()
