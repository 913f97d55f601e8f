"""The library's units and their storage: one float16 npz of all motions plus a JSON manifest.

``motions.npz`` holds ``rotations`` (sum of frames, J, 4) and ``root`` (sum of frames, 3),
float16, every unit's frames one after another; the manifest gives each unit's frame
offset and count. The zip is written with fixed timestamps and sorted entries so that a
rebuild reproduces the files byte for byte. Loading needs numpy only.
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gesticulate.constants import FPS
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import quat_continuous, quat_normalize
from gesticulate.paths import MODELS_DIR
from gesticulate.skeleton import Skeleton, canonical_skeleton

FORMAT = "gesticulate-gesture-library"
VERSION = 1
LIBRARY_DIR = MODELS_DIR / "library"
MANIFEST = "manifest.json"
MOTIONS = "motions.npz"

LICENCES = {
    "authored": "MIT (project licence)",
    "labanotation": "MIT (Microsoft gestureBotDesignKit)",
    "bandai": "CC BY-NC 4.0 (Bandai Namco Research Motion Dataset)",
}


@dataclass(frozen=True)
class Speech:
    """One synthesised sentence: which voice spoke it, at what rate, and for how long."""

    sentence: int
    voice: str
    pitch: int
    rate: int
    gap: int
    seconds: float


@dataclass(frozen=True)
class GestureUnit:
    """A semantic gesture unit; its motion lives in the library's motion store."""

    id: str
    type: str
    description: str
    sentences: tuple[str, ...]
    keywords: tuple[str, ...]
    source: str
    licence: str
    origin: str  # the source file or take it was made from
    variant: str  # what sets it apart from other units of its type
    side: str  # "left", "right", "both" or "none": which hands carry the gesture
    mirrored: bool
    fps: float
    frames: int
    offset: int = 0
    speech: tuple[Speech, ...] = field(default_factory=tuple)

    @property
    def duration(self) -> float:
        return self.frames / self.fps

    def to_json(self) -> dict[str, Any]:
        doc = asdict(self)
        doc["duration"] = round(self.duration, 4)
        doc["sentences"] = list(self.sentences)
        doc["keywords"] = list(self.keywords)
        doc["speech"] = [asdict(s) for s in self.speech]
        return doc

    @staticmethod
    def from_json(doc: dict[str, Any]) -> GestureUnit:
        doc = dict(doc)
        doc.pop("duration", None)
        doc["sentences"] = tuple(doc["sentences"])
        doc["keywords"] = tuple(doc["keywords"])
        doc["speech"] = tuple(Speech(**s) for s in doc.get("speech", []))
        return GestureUnit(**doc)


@dataclass
class GestureLibrary:
    """Units by id, and their motions on the canonical skeleton."""

    units: list[GestureUnit]
    rotations: np.ndarray  # (frames, J, 4) float16
    root: np.ndarray  # (frames, 3) float16
    skeleton: Skeleton
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._by_id = {u.id: u for u in self.units}
        if len(self._by_id) != len(self.units):
            raise ValueError("unit ids must be unique")

    def __len__(self) -> int:
        return len(self.units)

    def get(self, unit_id: str) -> GestureUnit:
        try:
            return self._by_id[unit_id]
        except KeyError:
            raise KeyError(f"no gesture unit {unit_id!r}") from None

    def motion(self, unit_id: str) -> Motion:
        u = self.get(unit_id)
        sl = slice(u.offset, u.offset + u.frames)
        rot = quat_continuous(quat_normalize(self.rotations[sl].astype(np.float64)), axis=0)
        meta: dict[str, object] = {"name": u.id, "type": u.type, "source": u.source}
        return Motion(self.skeleton, u.fps, self.root[sl].astype(np.float64), rot, meta)

    def types(self) -> dict[str, list[GestureUnit]]:
        out: dict[str, list[GestureUnit]] = {}
        for u in self.units:
            out.setdefault(u.type, []).append(u)
        return out


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=9) as zf:
        for name in sorted(arrays):
            arr = io.BytesIO()
            np.lib.format.write_array(arr, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, arr.getvalue(), compresslevel=9)
    return buf.getvalue()


def save_library(units: list[GestureUnit], motions: list[Motion], folder: Path, info: dict[str, Any]) -> list[GestureUnit]:
    """Write the store; returns the units with their offsets filled in."""
    folder.mkdir(parents=True, exist_ok=True)
    placed: list[GestureUnit] = []
    offset = 0
    for u, m in zip(units, motions, strict=True):
        placed.append(GestureUnit(**{**u.__dict__, "offset": offset, "frames": m.num_frames}))
        offset += m.num_frames
    rot = np.concatenate([quat_normalize(m.rotations) for m in motions]).astype(np.float16)
    root = np.concatenate([m.root_positions for m in motions]).astype(np.float16)
    (folder / MOTIONS).write_bytes(_npz_bytes({"rotations": rot, "root": root}))
    sk = motions[0].skeleton
    doc = {
        "format": FORMAT,
        "version": VERSION,
        "skeleton": sk.name,
        "joints": list(sk.names),
        "fps": FPS,
        "total_frames": offset,
        **info,
        "units": [u.to_json() for u in placed],
    }
    (folder / MANIFEST).write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n")
    return placed


def load_library(folder: Path | None = None) -> GestureLibrary:
    folder = LIBRARY_DIR if folder is None else folder
    doc = json.loads((folder / MANIFEST).read_text())
    if doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise ValueError(f"{folder / MANIFEST} is not a {FORMAT} v{VERSION} manifest")
    sk = canonical_skeleton()
    if tuple(doc["joints"]) != sk.names:
        raise ValueError("the library was built for another skeleton")
    with np.load(folder / MOTIONS, allow_pickle=False) as data:
        rot, root = data["rotations"], data["root"]
    units = [GestureUnit.from_json(u) for u in doc["units"]]
    info = {k: v for k, v in doc.items() if k != "units"}
    return GestureLibrary(units, rot, root, sk, info)
