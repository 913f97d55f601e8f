"""The joint-rotation JSON that the browser plays (schema: ``shared/motion.schema.json``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import quat_normalize
from gesticulate.skeleton import Skeleton

FORMAT = "gesticulate-motion"
VERSION = 1


def motion_to_json(
    motion: Motion,
    words: list[dict[str, Any]] | None = None,
    segments: list[dict[str, Any]] | None = None,
    gamma: float | None = None,
    decimals: int = 5,
) -> dict[str, Any]:
    q = np.round(quat_normalize(motion.rotations), decimals)
    root = np.round(motion.root_positions, 3)
    frames = [{"root": root[t].tolist(), "q": q[t].tolist()} for t in range(motion.num_frames)]
    meta = {k: v for k, v in motion.meta.items() if isinstance(v, (str, int, float, bool)) or v is None}
    return {
        "format": FORMAT,
        "version": VERSION,
        "fps": motion.fps,
        "skeleton": motion.skeleton.name,
        "joints": list(motion.skeleton.names),
        "frames": frames,
        "words": words or [],
        "segments": segments or [],
        "gamma": gamma,
        "meta": meta,
    }


def motion_from_json(doc: dict[str, Any], skeleton: Skeleton) -> Motion:
    """Parse and check a motion document against ``skeleton`` (joints matched by name)."""
    if doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise ValueError(f"not a {FORMAT} v{VERSION} document")
    joints = doc.get("joints")
    frames = doc.get("frames")
    if not isinstance(joints, list) or not isinstance(frames, list):
        raise ValueError("'joints' and 'frames' must be lists")
    try:
        order = [skeleton.index(n) for n in joints]
    except KeyError as err:
        raise ValueError(str(err)) from None
    rot = np.tile(np.array([0.0, 0.0, 0.0, 1.0]), (len(frames), skeleton.num_joints, 1))
    try:
        q = np.array([f["q"] for f in frames], dtype=np.float64).reshape(len(frames), len(joints), 4)
        root = np.array([f["root"] for f in frames], dtype=np.float64).reshape(len(frames), 3)
    except (KeyError, TypeError, ValueError):
        raise ValueError("each frame needs 'root' [x,y,z] and 'q' with one [x,y,z,w] per joint") from None
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(root))):
        raise ValueError("motion holds values that are not finite")
    rot[:, order] = quat_normalize(q)
    fps = float(doc.get("fps", 0))
    return Motion(skeleton, fps, root, rot, dict(doc.get("meta") or {}))
