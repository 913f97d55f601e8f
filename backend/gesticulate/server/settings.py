"""The server's configuration: one dataclass, every field overridable by an environment variable."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from gesticulate.paths import FRONTEND_DIST, MODELS_DIR, default_data_root
from gesticulate.pipeline.live import LiveConfig


def default_home(environ: Mapping[str, str] | None = None) -> Path:
    """Where takes are kept: ``$GESTICULATE_HOME``, else ``$XDG_DATA_HOME/gesticulate``, else ``~/.local/share/gesticulate``."""
    env = os.environ if environ is None else environ
    if env.get("GESTICULATE_HOME"):
        return Path(env["GESTICULATE_HOME"])
    xdg = env.get("XDG_DATA_HOME")
    return (Path(xdg) if xdg else Path.home() / ".local" / "share") / "gesticulate"


@dataclass(frozen=True)
class Settings:
    """Server configuration. `from_env` reads the variables named in each field's metadata."""

    home: Path = field(default_factory=default_home, metadata={"env": "GESTICULATE_HOME"})
    data_root: Path = field(default_factory=default_data_root, metadata={"env": "GESTICULATE_DATA"})
    models_dir: Path = field(default=MODELS_DIR, metadata={"env": "GESTICULATE_MODELS"})
    frontend_dist: Path = FRONTEND_DIST
    library_dir: Path = MODELS_DIR / "library"
    motion_cache_size: int = 32
    # The whole request body; checked against Content-Length and again while it streams in.
    max_upload_bytes: int = field(default=64 * 1024 * 1024, metadata={"env": "GESTICULATE_MAX_UPLOAD_BYTES"})
    max_seconds: float = field(default=300.0, metadata={"env": "GESTICULATE_MAX_SECONDS"})
    workers: int = field(default=2, metadata={"env": "GESTICULATE_WORKERS"})
    # onnxruntime threads of each worker's Synthesizer; 0: the CPU count shared among the workers.
    threads_per_worker: int = field(default=0, metadata={"env": "GESTICULATE_THREADS"})
    # Takes that may wait beyond the ones being made; more get 503 with Retry-After.
    queue_size: int = field(default=8, metadata={"env": "GESTICULATE_QUEUE_SIZE"})
    # Empty: no CORS headers at all, so browsers allow the same origin only.
    cors_origins: tuple[str, ...] = field(default=(), metadata={"env": "GESTICULATE_CORS_ORIGINS"})
    # New takes per client address and window; 0 turns the limit off.
    rate_limit: int = field(default=0, metadata={"env": "GESTICULATE_RATE_LIMIT"})
    rate_window_s: float = field(default=60.0, metadata={"env": "GESTICULATE_RATE_WINDOW"})
    # Live mode (docs/LIVE.md): sessions at once (0 turns it off), each one's length, the motion's delay behind the
    # voice and DDIM steps; the live process loads its models at the first session unless preloaded.
    live_sessions: int = field(default=4, metadata={"env": "GESTICULATE_LIVE_SESSIONS"})
    live_max_seconds: float = field(default=LiveConfig.max_seconds, metadata={"env": "GESTICULATE_LIVE_MAX_SECONDS"})
    live_delay_s: float = field(default=LiveConfig.delay_s, metadata={"env": "GESTICULATE_LIVE_DELAY"})
    live_steps: int = field(default=LiveConfig.steps, metadata={"env": "GESTICULATE_LIVE_STEPS"})
    live_preload: bool = field(default=False, metadata={"env": "GESTICULATE_LIVE_PRELOAD"})

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise ValueError(f"workers must be at least 1, got {self.workers}")
        if self.queue_size < 0 or self.max_upload_bytes <= 0 or self.max_seconds <= 0:
            raise ValueError("queue_size must be >= 0, max_upload_bytes and max_seconds > 0")
        if self.rate_limit < 0 or self.rate_window_s <= 0:
            raise ValueError("rate_limit must be >= 0 and rate_window_s > 0")
        if self.live_sessions < 0:
            raise ValueError(f"live_sessions must be >= 0, got {self.live_sessions}")
        self.live_config()  # checks the live settings

    def live_config(self) -> LiveConfig:
        return LiveConfig(delay_s=self.live_delay_s, steps=self.live_steps, max_seconds=self.live_max_seconds)

    @property
    def onnx_threads(self) -> int:
        if self.threads_per_worker > 0:
            return self.threads_per_worker
        return max(1, (os.cpu_count() or 1) // self.workers)

    @classmethod
    def from_env(cls, environ: Mapping[str, str] | None = None, **overrides: object) -> Settings:
        """The defaults, then the environment variables, then `overrides` (command-line flags)."""
        env = os.environ if environ is None else environ
        base = cls(home=default_home(env))
        # Any: each value has its own field's type (_parse follows the field's default), unknown to mypy here.
        values: dict[str, Any] = {}
        for f in fields(cls):
            name = f.metadata.get("env")
            if name and env.get(name, "") != "":
                values[f.name] = _parse(env[name], getattr(base, f.name), name)
        values.update({k: v for k, v in overrides.items() if v is not None})
        return replace(base, **values)


def _parse(text: str, default: object, name: str) -> object:
    try:
        if isinstance(default, bool):
            if text.strip().lower() not in ("0", "1", "true", "false", "yes", "no"):
                raise ValueError(text)
            return text.strip().lower() in ("1", "true", "yes")
        if isinstance(default, Path):
            return Path(text)
        if isinstance(default, tuple):
            return tuple(s.strip() for s in text.split(",") if s.strip())
        if isinstance(default, int):
            return int(text)
        if isinstance(default, float):
            return float(text)
    except ValueError:
        raise ValueError(f"{name}={text!r} is not a valid {type(default).__name__}") from None
    return text
