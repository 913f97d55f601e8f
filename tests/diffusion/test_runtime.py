"""The run-time path (shipped generator, text encoder, style, audio features) without torch."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MODEL = REPO / "models" / "generator"

SCRIPT = """
import json, sys
import numpy as np
from gesticulate.audio.features import audio_features
from gesticulate.diffusion.sampler import generate
from gesticulate.style.gamma import auto_gamma
from gesticulate.text.encoder import default_encoder
from gesticulate.text.frames import Word
from gesticulate.motion.motion import Motion
wave = (0.2 * np.sin(2 * np.pi * 150 * np.arange(16000 * 5) / 16000)).astype(np.float32)
feats = audio_features(wave)
words = [Word("I", 0.2, 0.4), Word("am", 0.4, 0.6), Word("so", 0.6, 0.9), Word("tired", 0.9, 1.5)]
m = generate(feats, words, "energetic", None, None, 4, None, 3)
m2 = generate(feats, words, "energetic", m.slice(0, 40), 60, 4, 0.5, 3)
print(json.dumps({"frames": m.num_frames, "gamma": m.meta["gamma"], "inverted": m.meta["inverted_prompt"],
                  "finite": bool(np.isfinite(m.rotations).all()), "frames2": m2.num_frames,
                  "torch": "torch" in sys.modules}))
"""


@pytest.mark.skipif(not (MODEL / "denoiser.onnx").is_file(), reason="no shipped generator in models/generator")
def test_runtime_generates_without_torch() -> None:
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=120, cwd=REPO)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out == {"frames": 150, "gamma": out["gamma"], "inverted": "lethargic", "finite": True, "frames2": 60, "torch": False}
    assert 0.2 < out["gamma"] < 1.0
