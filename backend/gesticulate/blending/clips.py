"""A retrieved unit's frames on the timeline, and the frames the generator must hold fixed.

Only a clip's *core* (all but its cross-faded ends) is known to the generator: the ends are
where the seams are joined (``blending.seams``), so the generator draws into them freely first.
A unit may hold only some channels (its upper body): the generator draws the rest of its frames
too, and the clip then takes those generated channels as its own (``adopt_generated``), so its
seams join only what the unit brought.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from gesticulate.retrieval.inference import Placement

Array = NDArray[np.float32]


@dataclass(frozen=True)
class Clip:
    """A unit's normalised features on the timeline: ``features[i]`` is timeline frame ``start + i``."""

    placement: Placement
    start: int
    features: Array
    fade_in: int  # frames cross-faded at the start
    fade_out: int
    # (len(features), held joints): where a keyed pose holds, the share of the drawn motion each of its arm and head
    # joints takes (``blending.holds``); None: it holds nothing
    hold: NDArray[np.float32] | None = None

    @property
    def stop(self) -> int:
        return self.start + len(self.features)

    @property
    def core(self) -> tuple[int, int]:
        return self.start + self.fade_in, self.stop - self.fade_out

    @property
    def holding(self) -> NDArray[np.int64]:
        """Frames of the clip (0 is its first) where its pose holds (``blending.holds``)."""
        if self.hold is None:
            return np.zeros(0, np.int64)
        return np.flatnonzero(np.any(self.hold[: len(self.features)] > 0, axis=1))

    @property
    def third(self) -> int:
        """Timeline frame of the unit's one-third point (the placement's anchor on its word)."""
        return self.start + len(self.features) // 3


def held_mask(clips: list[Clip], n_frames: int) -> NDArray[np.bool_]:
    """(T,): the frames of the clips' cores."""
    mask = np.zeros(n_frames, bool)
    for c in clips:
        mask[c.core[0] : c.core[1]] = True
    return mask


def known_frames(
    clips: list[Clip], n_frames: int, dim: int, channels: NDArray[np.bool_] | None = None,
    free_in_holds: NDArray[np.bool_] | None = None,
) -> tuple[Array, NDArray[np.bool_]]:
    """(T, D) features and the mask of the clips' cores: what generation holds fixed.

    The mask is (T,) whole frames, or (T, D) with only ``channels`` (D,) held when they are given; of those,
    ``free_in_holds`` (D,) are left to the generator on the frames where a clip's pose holds (``blending.holds``).
    """
    known = np.zeros((n_frames, dim), np.float32)
    for c in clips:
        a, b = c.core
        known[a:b] = c.features[a - c.start : b - c.start]
    frames = held_mask(clips, n_frames)
    if channels is None:
        return known, frames
    mask = frames[:, None] & channels[None, :]
    if free_in_holds is not None:
        for c in clips:
            at = c.start + c.holding
            at = at[(at >= 0) & (at < n_frames)]
            mask[np.ix_(at, np.flatnonzero(free_in_holds))] = False
    return known, mask


def adopt_generated(clips: list[Clip], generated: Array, channels: NDArray[np.bool_]) -> list[Clip]:
    """The clips with every channel outside ``channels`` taken from the generated timeline over their span."""
    return [replace(c, features=np.where(channels, c.features, generated[c.start : c.stop]).astype(np.float32))
            for c in clips]
