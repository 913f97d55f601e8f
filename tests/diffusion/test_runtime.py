"""The run-time path (shipped generator, text encoder, style, audio features) without torch."""

import json
import subprocess
import sys

import pytest

from gesticulate.paths import MODELS_DIR, REPO_ROOT

MODEL = MODELS_DIR / "generator"

SCRIPT = """
import json, sys
import numpy as np
from gesticulate.audio.features import audio_features
from gesticulate.constants import FPS
from gesticulate.diffusion.sampler import Generator
from gesticulate.pipeline.compose import generate_around
from gesticulate.pipeline.conditions import build_conditions
from gesticulate.text.encoder import default_encoder
from gesticulate.transcript.words import Word
enc = default_encoder()
gen = Generator.load()
wave = (0.2 * np.sin(2 * np.pi * 150 * np.arange(16000 * 5) / 16000)).astype(np.float32)
feats = audio_features(wave)
words = [Word("I", 0.2, 0.4), Word("am", 0.4, 0.6), Word("so", 0.6, 0.9), Word("tired", 0.9, 1.5)]
cond, choice = build_conditions(feats, words, "energetic", None, enc, FPS)
rng = np.random.default_rng(3)
m = gen.decode_motion(generate_around(gen, cond, [], len(feats), gen.seed_features(None), 4, rng)[0])
cond2, _ = build_conditions(feats[:60], words, "energetic", 0.5, enc, FPS)
m2 = gen.decode_motion(generate_around(gen, cond2, [], 60, gen.seed_features(m.slice(0, 40)), 4, rng)[0])
print(json.dumps({"frames": m.num_frames, "gamma": choice.gamma, "inverted": choice.inverted_prompt,
                  "finite": bool(np.isfinite(m.rotations).all() and np.isfinite(m2.rotations).all()),
                  "frames2": m2.num_frames, "torch": "torch" in sys.modules}))
"""


@pytest.mark.skipif(not (MODEL / "denoiser.onnx").is_file(), reason="no shipped generator in models/generator")
def test_runtime_generates_without_torch() -> None:
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=120, cwd=REPO_ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out == {"frames": 150, "gamma": out["gamma"], "inverted": "lethargic", "finite": True, "frames2": 60, "torch": False}
    assert 0.2 < out["gamma"] < 1.0
