"""The JSON shapes of the takes API (they make the OpenAPI schema the fuzz test checks answers against)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel

from gesticulate.constants import GAMMA_RANGE
from gesticulate.server.uploads import MAX_SEED

TakeStatus = Literal["queued", "running", "done", "failed"]


class Take(BaseModel):
    id: str
    status: TakeStatus
    stage: str | None = None
    progress: float = 0.0
    error: str | None = None
    created: str
    finished: str | None = None
    filename: str
    duration: float
    frames: int | None = None
    fps: float | None = None
    style: str = ""
    transcript: str | None = None
    gamma_requested: float | None = None
    gamma: float | None = None
    inverted_prompt: str | None = None
    seed: int = 0
    words: int | None = None
    segments: int | None = None
    timings: dict[str, float] = {}


class TakeList(BaseModel):
    takes: list[Take]


class QueueState(BaseModel):
    running: int
    queued: int
    capacity: int


class Health(BaseModel):
    status: str
    version: str
    queue: QueueState


class ErrorDetail(BaseModel):
    detail: str


def errors(*codes: int) -> dict[int | str, dict[str, object]]:
    """OpenAPI entries for our JSON error answers."""
    return {code: {"model": ErrorDetail} for code in codes}


TAKE_FORM = {
    "requestBody": {
        "required": True,
        "content": {
            "multipart/form-data": {
                "schema": {
                    "type": "object",
                    "required": ["audio"],
                    "properties": {
                        "audio": {"type": "string", "format": "binary",
                                  "description": "the speech: wav, mp3, ogg/opus, webm/opus, m4a, flac, ..."},
                        "style": {"type": "string", "description": "style command; cut to 200 characters"},
                        "transcript": {"type": "string", "description": "when given: forced alignment, no recognition"},
                        "gamma": {"type": "number", "minimum": GAMMA_RANGE[0], "maximum": GAMMA_RANGE[1],
                                  "description": "style strength; empty or absent: automatic"},
                        "seed": {"type": "integer", "minimum": 0, "maximum": MAX_SEED},
                    },
                }
            }
        },
    }
}
