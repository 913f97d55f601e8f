"""How much of held-out motion the generator's motion basis keeps: joint-angle error after encode + decode.

Usage: python benchmarks/basis_fidelity.py [MODEL_DIR] [--data-root PATH]
Held out as in training: the last 20 % of the BEAT2 take and the Bandai hold-out takes.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from gesticulate.diffusion.representation import ROOT_DIMS, MotionBasis, Normalizer
from gesticulate.diffusion.sampler import DEFAULT_DIR
from gesticulate.motion.rotations import quat_angle, quat_conjugate, quat_multiply, sixd_to_quat
from gesticulate.paths import default_data_root
from gesticulate.training.data import Clip, load_bandai_clips, load_beat2_folder, split_clip


def angle_errors(clips: list[Clip], normalizer: Normalizer, basis: MotionBasis) -> np.ndarray:
    """(frames, joints) degrees between each joint's rotation and its round trip through the basis."""
    x = np.concatenate([c.motion for c in clips]).astype(np.float64)
    back = normalizer.decode(basis.decode(basis.encode(normalizer.encode(x))))
    q, q_back = (sixd_to_quat(a[:, ROOT_DIMS:].reshape(len(a), -1, 6)) for a in (x, back))
    return np.degrees(quat_angle(quat_multiply(quat_conjugate(q), q_back)))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("model_dir", nargs="?", default=str(DEFAULT_DIR))
    parser.add_argument("--data-root", default=str(default_data_root()))
    args = parser.parse_args()
    folder, root = Path(args.model_dir), Path(args.data_root)
    normalizer, basis = Normalizer.load(folder / "normalizer.npz"), MotionBasis.load(folder / "basis.npz")
    held = {"BEAT2 (last 20 %)": [split_clip(c)[1] for c in load_beat2_folder(root / "beat2", None)],
            "Bandai hold-out": load_bandai_clips(root, "holdout")}
    for name, clips in held.items():
        e = angle_errors(clips, normalizer, basis)
        print(f"{name}: {basis.dims} axes, mean {e.mean():.2f} deg per joint, p99 {np.percentile(e, 99):.2f}, "
              f"worst joint's mean {e.mean(axis=0).max():.2f}")


if __name__ == "__main__":
    main()
