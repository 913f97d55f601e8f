"""How the library's units move, per source, against real conversational capture (the BEAT2 take).

For each source (authored, labanotation, bandai) and for the capture: unit length (median, p90), the wrists'
speed while they move (median over frames where a wrist moves faster than ``MOVING_CM_S``; wrist positions
relative to the hips, so a unit's root does not count) and the wrists' acceleration p99. ``--library DIR``
measures another build (e.g. the one before a tempo change) beside the shipped one, in the same run.

    .venv/bin/python benchmarks/bench_library_motion.py [--library build/library-v4] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from gesticulate.blending.smoothness import joint_accelerations
from gesticulate.importers.catalog import find_takes
from gesticulate.library import load_library
from gesticulate.library.store import GestureLibrary
from gesticulate.motion.motion import Motion
from gesticulate.paths import default_data_root

WRISTS = ("LeftHand", "RightHand")
MOVING_CM_S = 10.0
BEAT2_TAKE = "beat2-2_scott_0_1_1"


def wrist_speeds(motion: Motion) -> np.ndarray:
    """(T-1, 2) cm/s of the wrists relative to the hips."""
    sk = motion.skeleton
    pos = motion.positions()
    rel = pos[:, [sk.index(w) for w in WRISTS]] - pos[:, [sk.index("Hips")]]
    return np.linalg.norm(np.diff(rel, axis=0), axis=-1) * motion.fps


def figures(motions: list[Motion]) -> dict[str, float]:
    sk = motions[0].skeleton
    wrists = [sk.index(w) for w in WRISTS]
    speed = np.concatenate([wrist_speeds(m).ravel() for m in motions])
    acc = np.concatenate([joint_accelerations(m)[:, wrists].ravel() for m in motions])
    seconds = np.array([m.num_frames / m.fps for m in motions])
    return {"units": len(motions), "seconds_median": float(np.median(seconds)),
            "seconds_p90": float(np.percentile(seconds, 90)),
            "wrist_speed_moving_median_cm_s": float(np.median(speed[speed > MOVING_CM_S])),
            "wrist_accel_p99_cm_s2": float(np.percentile(acc, 99))}


def by_source(lib: GestureLibrary) -> dict[str, dict[str, float]]:
    sources = sorted({u.source for u in lib.units})
    return {s: figures([lib.motion(u.id) for u in lib.units if u.source == s]) for s in sources}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--library", help="another library build to measure beside the shipped one")
    parser.add_argument("--json")
    args = parser.parse_args()
    capture = next(t for t in find_takes(default_data_root()) if t.id == BEAT2_TAKE).load()
    report: dict[str, object] = {"capture": figures([capture]), "shipped": by_source(load_library())}
    if args.library:
        report["other"] = {"folder": args.library, **by_source(load_library(Path(args.library)))}
    text = json.dumps(report, indent=1)
    print(text)
    if args.json:
        Path(args.json).write_text(text + "\n")


if __name__ == "__main__":
    main()
