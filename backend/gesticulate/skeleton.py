"""The skeleton: joint names, parents and rest offsets, shared with the frontend."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.paths import SHARED_DIR


@dataclass(frozen=True)
class Skeleton:
    """A joint tree in parent-before-child order.

    ``offsets[j]`` is joint ``j``'s rest position in its parent's frame (the root's is its
    rest position in the world). ``end_sites`` maps a joint index to the offset of the
    bone tip that BVH writes as ``End Site``.
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: NDArray[np.float64]
    end_sites: dict[int, NDArray[np.float64]] = field(default_factory=dict)
    mirror: tuple[int, ...] = ()
    name: str = "skeleton"

    def __post_init__(self) -> None:
        if len(self.names) != len(self.parents) or self.offsets.shape != (len(self.names), 3):
            raise ValueError("names, parents and offsets must describe the same joints")
        for j, p in enumerate(self.parents):
            if p >= j or (p < 0 and j != 0):
                raise ValueError(f"joint {self.names[j]!r} must come after its parent")

    @property
    def num_joints(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no joint named {name!r} in skeleton {self.name!r}") from None

    def children(self, joint: int) -> list[int]:
        return [j for j, p in enumerate(self.parents) if p == joint]

    def subtree(self, joint: int) -> list[int]:
        """The joint and every joint below it (parents come before children in a skeleton)."""
        inside = {joint}
        for j, p in enumerate(self.parents):
            if p in inside:
                inside.add(j)
        return sorted(inside)

    def bone_tip(self, joint: int) -> NDArray[np.float64] | None:
        """Offset that a joint's bone points along: its first child, else its end site."""
        kids = self.children(joint)
        if kids:
            return self.offsets[kids[0]]
        return self.end_sites.get(joint)

    def rest_positions(self) -> NDArray[np.float64]:
        pos = np.zeros((self.num_joints, 3))
        for j, p in enumerate(self.parents):
            pos[j] = self.offsets[j] if p < 0 else pos[p] + self.offsets[j]
        return pos


def skeleton_from_json(doc: dict) -> Skeleton:
    joints = doc["joints"]
    names = tuple(j["name"] for j in joints)
    index = {n: i for i, n in enumerate(names)}
    parents = tuple(-1 if j["parent"] is None else index[j["parent"]] for j in joints)
    offsets = np.array([j["offset"] for j in joints], dtype=np.float64)
    ends = {i: np.array(j["end_site"], dtype=np.float64) for i, j in enumerate(joints) if "end_site" in j}
    mirror_names = doc.get("mirror", {})
    mirror = tuple(index[mirror_names.get(n, n)] for n in names)
    return Skeleton(names, parents, offsets, ends, mirror, doc.get("name", "skeleton"))


@lru_cache(maxsize=1)
def canonical_skeleton() -> Skeleton:
    """The output skeleton of every Gesticulate motion (``shared/skeleton.json``)."""
    return load_skeleton(SHARED_DIR / "skeleton.json")


def load_skeleton(path: Path) -> Skeleton:
    return skeleton_from_json(json.loads(path.read_text()))
