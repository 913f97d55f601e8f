"""Time run-time sampling of 900 frames (60 s) with the shipped generator, numpy + onnxruntime only.

Usage: python benchmarks/bench_generator.py [MODEL_DIR] [--steps N] [--repeats R]
Prints the wall time of each run and the best. It times the pipeline's own generation stage:
the conditions the pipeline builds (``pipeline.conditions``), then ``pipeline.compose.generate_around``
with no retrieved units. Speech features and words are synthetic (a 60 s pulse train with words
every 0.4 s) so the benchmark needs no data folder; the text encoder's time for the words is included.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from gesticulate.audio.features import audio_features
from gesticulate.constants import FPS
from gesticulate.diffusion.sampler import DEFAULT_DIR, Generator
from gesticulate.pipeline.compose import generate_around
from gesticulate.pipeline.conditions import build_conditions
from gesticulate.text.encoder import default_encoder
from gesticulate.transcript.words import Word


def synthetic_speech(seconds: float = 60.0, sr: int = 16000) -> tuple[np.ndarray, list[Word]]:
    t = np.arange(int(seconds * sr)) / sr
    envelope = (np.sin(2 * np.pi * 2.5 * t) > 0.2).astype(np.float32)
    wave = 0.3 * envelope * np.sin(2 * np.pi * (140 + 30 * np.sin(2 * np.pi * 0.5 * t)) * t)
    vocab = ["so", "the", "first", "thing", "we", "need", "is", "a", "plan", "and", "then", "go"]
    words = [Word(vocab[i % len(vocab)], 0.4 * i, 0.4 * i + 0.3) for i in range(int(seconds / 0.4))]
    return wave.astype(np.float32), words


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("model_dir", nargs="?", default=str(DEFAULT_DIR))
    parser.add_argument("--steps", type=int, default=None)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    wave, words = synthetic_speech()
    feats = audio_features(wave)
    gen = Generator.load(Path(args.model_dir), threads=args.threads)
    encoder = default_encoder()
    steps = args.steps or gen.cfg.sample_steps

    def run(n: int, seed: int) -> int:
        cond, _ = build_conditions(feats[:n], words, "excited", None, encoder, FPS)
        generated, _ = generate_around(gen, cond, [], n, gen.seed_features(None), steps, np.random.default_rng(seed))
        return gen.decode_motion(generated).num_frames

    run(150, 0)  # warm-up: sessions, caches
    times = []
    for r in range(args.repeats):
        start = time.perf_counter()
        frames = run(900, r)
        times.append(time.perf_counter() - start)
        print(f"run {r + 1}: {frames} frames in {times[-1]:.2f} s")
    print(f"best: {min(times):.2f} s for 900 frames (60 s at 30 fps), {steps} DDIM steps, style guidance on, "
          f"{args.threads} threads, {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
