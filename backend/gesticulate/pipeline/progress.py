"""A progress bar by stage for the terminal (stderr), silent when stderr is not a terminal."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import TextIO

from gesticulate.pipeline.synthesize import overall_fraction

WIDTH = 30


@dataclass
class TerminalProgress:
    stream: TextIO = field(default_factory=lambda: sys.stderr)
    enabled: bool | None = None  # None: only on a terminal
    _t0: float = field(default_factory=time.perf_counter)

    def __post_init__(self) -> None:
        if self.enabled is None:
            self.enabled = self.stream.isatty()

    def __call__(self, stage: str, fraction: float) -> None:
        if not self.enabled:
            return
        total = overall_fraction(stage, fraction)
        filled = round(total * WIDTH)
        bar = "#" * filled + "-" * (WIDTH - filled)
        self.stream.write(f"\r[{bar}] {total * 100:5.1f}%  {stage:<10} {time.perf_counter() - self._t0:6.1f} s")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
