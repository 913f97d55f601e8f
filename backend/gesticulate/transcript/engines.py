"""Which recogniser: the engines by name, configured from flags and the environment, loaded once.

Precedence: the caller's arguments (CLI flags) > `GESTICULATE_ASR` / `GESTICULATE_ASR_MODEL` >
the defaults (Whisper base, assembled at install time: models/asr/README.md). Loading Whisper
costs ~0.5 s and ~300 MB, so a process loads one recogniser and keeps it for every take.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from gesticulate.transcript.recognize import PocketsphinxRecognizer, RecognizerConfig
from gesticulate.transcript.recognizer import Recognizer
from gesticulate.transcript.whisper import WhisperConfig, WhisperRecognizer

ENGINES = ("whisper", "pocketsphinx")
DEFAULT_ENGINE = "whisper"
ENGINE_ENV = "GESTICULATE_ASR"
MODEL_ENV = "GESTICULATE_ASR_MODEL"


@dataclass(frozen=True)
class AsrConfig:
    engine: str = DEFAULT_ENGINE
    whisper: WhisperConfig = field(default_factory=WhisperConfig)
    pocketsphinx: RecognizerConfig = field(default_factory=RecognizerConfig)

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise ValueError(f"unknown speech recogniser {self.engine!r}: choose one of {', '.join(ENGINES)}")

    @classmethod
    def from_env(cls, engine: str | None = None, model_dir: Path | None = None, threads: int | None = None,
                 env: Mapping[str, str] = os.environ) -> AsrConfig:
        """``threads``: pocketsphinx's worker processes; Whisper keeps its one thread (``WhisperConfig.threads``)."""
        chosen = (engine or env.get(ENGINE_ENV) or DEFAULT_ENGINE).strip().lower()
        folder = model_dir or (Path(env[MODEL_ENV]) if env.get(MODEL_ENV) else None)
        sphinx = RecognizerConfig() if threads is None else RecognizerConfig(workers=threads)
        return cls(chosen, WhisperConfig(model_dir=folder), sphinx)


def load_recognizer(config: AsrConfig = AsrConfig()) -> Recognizer:
    """The configured engine, ready (AsrModelError for a missing or damaged Whisper folder, naming the fallback)."""
    if config.engine == "pocketsphinx":
        return PocketsphinxRecognizer(config.pocketsphinx)
    return WhisperRecognizer(config.whisper)
