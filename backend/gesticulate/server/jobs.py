"""What the server sends a worker process for one take: one definition, both ends of the pipe."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gesticulate.pipeline import SynthesisRequest


@dataclass(frozen=True)
class TakeJob:
    """One take for a worker process: the request, where its audio is saved, what it has cost so far."""

    take_id: str
    folder: Path
    request: SynthesisRequest
    timings: dict[str, float]
    max_seconds: float

    def to_message(self) -> dict[str, Any]:
        return {"take": self.take_id, "folder": str(self.folder), "request": self.request.to_message(),
                "timings": self.timings, "max_seconds": self.max_seconds}

    @classmethod
    def from_message(cls, message: dict[str, Any]) -> TakeJob:
        return cls(message["take"], Path(message["folder"]), SynthesisRequest.from_message(message["request"]),
                   dict(message["timings"]), float(message["max_seconds"]))
