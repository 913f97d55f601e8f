"""Loading the synthesis models at start-up, with an error that names the file at fault."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from gesticulate.audio.decode import DEFAULT_SAMPLE_RATE, DecodedAudio
from gesticulate.pipeline import SynthesisRequest, Synthesizer
from gesticulate.transcript.asr_model import AsrModelError


class ModelLoadError(RuntimeError):
    """The models could not be loaded; the message names the file and is meant for whoever runs the server."""


def load_synthesizer(models_dir: Path, threads: int) -> Synthesizer:
    try:
        return Synthesizer.load(models_dir, threads=threads)  # the recogniser: GESTICULATE_ASR / GESTICULATE_ASR_MODEL
    except AsrModelError as err:  # its message already says what to do
        raise ModelLoadError(str(err)) from None
    except Exception as err:
        raise ModelLoadError(_diagnose(models_dir, err)) from None


def warm_up(synthesizer: Synthesizer, models_dir: Path) -> None:
    """Make one short take before the first real one.

    It proves the models run, not just load, and pays the first use's lazy imports at start-up
    instead of in a visitor's take (librosa's melspectrogram pulls in scipy.signal and numba: about
    7 s measured on the first call). Done in one thread: librosa parses its stubs with `ast` on first
    use, which is not thread-safe in CPython 3.11 (two threads doing it at once crashed a take).
    """
    silence = DecodedAudio(np.zeros(DEFAULT_SAMPLE_RATE, np.float32), DEFAULT_SAMPLE_RATE, "wav", "pcm_s16le",
                           DEFAULT_SAMPLE_RATE, 1)
    try:
        synthesizer.synthesize(silence, SynthesisRequest(style="calm"))
    except Exception as err:
        raise ModelLoadError(f"the models in {models_dir} load but do not run: {type(err).__name__}: {err}") from None


def _diagnose(models_dir: Path, err: Exception) -> str:
    """Say which model file is missing or unreadable (the loaders' own errors often do not)."""
    hint = "reinstall or re-export the models"
    if isinstance(err, FileNotFoundError) and err.filename:
        return f"model file missing: {err.filename} ({hint})"
    # onnxruntime's NO_SUCHFILE is no FileNotFoundError, but its message has the path.
    for named in re.findall(re.escape(str(models_dir)) + r"[^\s'\"]*", str(err)):
        if not Path(named).exists():
            return f"model file missing: {named} ({hint})"
    for path in sorted(p for p in models_dir.rglob("*") if p.is_file()):
        problem = _check_file(path)
        if problem:
            return f"model file unreadable: {path}: {problem} ({hint})"
    # Every file reads: one holds other content than this code expects (e.g. a model exported by an older version).
    return f"cannot load the models of {models_dir}: {type(err).__name__}: {err} ({hint})"


def _check_file(path: Path) -> str | None:
    """What is wrong with one model file, or None when it reads fine (only run after a failed load)."""
    try:
        if path.suffix == ".json":
            json.loads(path.read_text())
        elif path.suffix == ".npz":
            with np.load(path) as z:
                _ = [z[name] for name in z.files]  # reading each array checks its CRC
        elif path.suffix == ".onnx":
            import onnxruntime

            onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    except Exception as problem:  # onnxruntime's parse errors are their own exception types, not OSError/ValueError
        return f"{type(problem).__name__}: {str(problem).strip()[:300]}"
    return None
