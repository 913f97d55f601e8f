"""Reading a new take's multipart form: streamed, size-limited, every field checked.

The body is parsed as it arrives (Starlette's multipart parser over a counting stream), so an
upload over the limit is stopped with 413 without being read to the end, and one cut off by the
client ends here before anything is saved.
"""

from __future__ import annotations

import math
import unicodedata
from dataclasses import dataclass

from starlette.datastructures import UploadFile
from starlette.formparsers import MultiPartException, MultiPartParser
from starlette.requests import ClientDisconnect, Request

from gesticulate.constants import GAMMA_RANGE
from gesticulate.server.limits import BodyTooLarge, limited

MAX_TRANSCRIPT_CHARS = 20_000
MAX_SEED = 2**32 - 1
MAX_FILENAME_CHARS = 120
# Text fields are small; the spooled audio part is bounded by the body limit instead.
_MAX_FIELD_BYTES = 256 * 1024
_FIELD_HELP = "send the take as multipart/form-data with the speech file in a field named 'audio'"


class FormError(Exception):
    def __init__(self, status: int, detail: str) -> None:
        super().__init__(detail)
        self.status = status
        self.detail = detail


@dataclass(frozen=True)
class TakeForm:
    audio: bytes
    filename: str
    style: str
    transcript: str | None
    gamma: float | None
    seed: int


def check_request_head(request: Request, max_bytes: int) -> None:
    """What the headers alone can tell: an empty body, a wrong content type, a declared size over the limit."""
    length = request.headers.get("content-length")
    if length is not None and length.strip() == "0":
        raise FormError(400, f"the request body is empty: {_FIELD_HELP}")
    ctype = request.headers.get("content-type", "")
    if ctype.split(";")[0].strip().lower() != "multipart/form-data":
        raise FormError(415, f"{_FIELD_HELP} (got {ctype.split(';')[0][:60] or 'no content type'})")
    if length is not None and length.strip().isdigit() and int(length) > max_bytes:
        raise FormError(413, too_large(max_bytes))


def too_large(max_bytes: int) -> str:
    return f"the upload is larger than the allowed {max_bytes / (1024 * 1024):g} MB"


async def read_take_form(request: Request, max_bytes: int) -> TakeForm:
    """The form of a request whose head passed `check_request_head`."""
    parser = MultiPartParser(request.headers, limited(request.stream(), max_bytes), max_files=2, max_fields=16,
                             max_part_size=_MAX_FIELD_BYTES)
    try:
        form = await parser.parse()
    except BodyTooLarge:
        raise FormError(413, too_large(max_bytes)) from None
    except ClientDisconnect:
        raise FormError(400, "the upload was interrupted") from None
    except MultiPartException as err:
        raise FormError(400, f"the multipart body is malformed ({err.message})") from None
    try:
        audio = form.get("audio")
        if not isinstance(audio, UploadFile):
            raise FormError(422, f"the speech file is missing: {_FIELD_HELP}")
        data = await audio.read()
        if not data:
            raise FormError(400, "the audio file is empty")
        return TakeForm(
            audio=data,
            filename=display_name(audio.filename),
            style=_text(form.get("style"), "style"),
            transcript=_transcript(form.get("transcript")),
            gamma=_gamma(form.get("gamma")),
            seed=_seed(form.get("seed")),
        )
    finally:
        await form.close()


def display_name(filename: str | None) -> str:
    """The uploaded file's name for display only: last path part, printable characters, bounded length."""
    base = (filename or "").replace("\\", "/").rsplit("/", 1)[-1]
    clean = "".join(c for c in base if unicodedata.category(c)[0] != "C").strip()
    return clean[:MAX_FILENAME_CHARS] or "upload"


def _text(value: object, name: str) -> str:
    if value is None:
        return ""
    if not isinstance(value, str):
        raise FormError(422, f"'{name}' must be text, not a file")
    return value


def _transcript(value: object) -> str | None:
    text = _text(value, "transcript").strip()
    if len(text) > MAX_TRANSCRIPT_CHARS:
        raise FormError(422, f"the transcript is longer than {MAX_TRANSCRIPT_CHARS} characters")
    return text or None


def _gamma(value: object) -> float | None:
    text = _text(value, "gamma").strip()
    if not text or text.lower() in {"auto", "null", "none"}:
        return None
    lo, hi = GAMMA_RANGE
    try:
        gamma = float(text)
    except ValueError:
        raise FormError(422, f"gamma must be a number in [{lo:g}, {hi:g}] or empty (automatic), got {text[:40]!r}") from None
    if not math.isfinite(gamma) or not lo <= gamma <= hi:
        raise FormError(422, f"gamma must lie in [{lo:g}, {hi:g}], got {text[:40]}")
    return gamma


def _seed(value: object) -> int:
    text = _text(value, "seed").strip()
    if not text:
        return 0
    try:
        seed = int(text)
    except ValueError:
        raise FormError(422, f"seed must be a whole number, got {text[:40]!r}") from None
    if not 0 <= seed <= MAX_SEED:
        raise FormError(422, f"seed must lie in [0, {MAX_SEED}]")
    return seed
