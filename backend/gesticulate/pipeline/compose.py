"""Retrieved units on the timeline, and the generation that draws everything around them (METHOD.md part 4).

1. Each placed unit becomes a clip of known frames (``blending.clips``); only its core is held fixed,
   and of it only the upper body: legs, hips and the root path stay the generated motion's, so a
   gesture never changes the stance (a hand-shape unit would otherwise straighten the legs).
   Where a keyed pose holds still, its arms and head are not held either (``blending.holds``).
2. The generator draws the whole timeline in overlapping windows, each seeded by the last
   frames of the one before, with the clip cores inpainted as known frames; the held poses then
   take a share of what was drawn over them.

The seams are joined afterwards, as their own stage (``blending.seams``). All of it runs on the
generator's normalised feature vectors.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from gesticulate.blending.clips import Clip, adopt_generated, known_frames
from gesticulate.blending.holds import DEFAULT_HOLDS, HoldConfig, enliven_holds, hold_channels, hold_weights
from gesticulate.constants import FPS
from gesticulate.diffusion.representation import joint_channels, upper_body_channels
from gesticulate.diffusion.sampler import Conditions, Generator
from gesticulate.library.store import GestureLibrary
from gesticulate.motion.motion import resample
from gesticulate.motion.rotations import quat_conjugate, quat_heading, quat_multiply
from gesticulate.retrieval.inference import Placement
from gesticulate.skeleton import canonical_skeleton

Array = NDArray[np.float32]
Progress = Callable[[float], None]


def place_clips(
    placements: list[Placement], library: GestureLibrary, generator: Generator, n_frames: int, fade: int,
    holds: HoldConfig | None = DEFAULT_HOLDS,
) -> list[Clip]:
    """The placements as clips of normalised features, cut to the timeline, one-third points kept in their cores.

    ``holds`` None: a keyed pose holds exactly still, as before ``blending.holds``.
    """
    clips: list[Clip] = []
    for p in placements:
        motion = resample(library.motion(p.unit), FPS)
        feats = generator.encode_motion(motion)
        start = round(p.start * FPS)
        lo, hi = max(0, -start), min(len(feats), n_frames - start)
        if hi - lo < 3:
            continue
        feats, start = feats[lo:hi], start + lo
        # The cross-fade must end before the one-third point, which has to show the unit itself.
        h = max(1, min(fade, len(feats) // 3 - 1))
        # A clip on the first frame still fades in: from the seed pose the timeline starts in.
        h_out = h if start + len(feats) < n_frames else 0
        hold = None if holds is None else hold_weights(motion.slice(lo, hi), (h, len(feats) - h_out), holds)
        if hold is not None and not hold.any():
            hold = None  # the unit never holds still: nothing to free or to turn
        clips.append(Clip(p, start, feats, h, h_out, hold))
    return clips


def generate_around(
    generator: Generator, cond: Conditions, clips: list[Clip], n_frames: int, seed: Array | None, steps: int,
    rng: np.random.Generator, progress: Progress | None = None, whole_body: bool = False,
) -> tuple[Array, list[Clip]]:
    """(n_frames, D) normalised features, windows seeded by their predecessor around the clips' held cores,
    and the clips as the seams must join them (their channels that were not held, as generated).

    ``whole_body`` holds every channel of a unit (its own legs and root path), as before units drove the upper body only.
    """
    sk = canonical_skeleton()
    channels = None if whole_body else upper_body_channels(sk)
    known, mask = known_frames(clips, n_frames, generator.feature_dim, channels, hold_channels(sk))
    generated = generator.sample_features(cond, n_frames, seed, steps, rng, known, mask, progress)
    if channels is None:
        return generated, clips
    generated, clips = enliven_holds(generator, generated, clips, sk)
    generated, clips = keep_torso_lean(generator, generated, clips)
    return generated, adopt_generated(clips, generated, channels)


def keep_torso_lean(generator: Generator, generated: Array, clips: list[Clip]) -> tuple[Array, list[Clip]]:
    """The units' spines turned so that each torso leans as in the unit, over the generated hips.

    The spine's rotation is local to the hips: over hips that tilt otherwise than the unit's own, the
    unit's spine would lean the whole torso (measured: ~15 degrees on a captured wave). So the spine
    keeps the unit's torso orientation relative to the body's heading, and the heading is the generated one.
    """
    sk = canonical_skeleton()
    hips, spine = sk.index("Hips"), sk.index("Spine")
    out = generated.copy()
    turned = []
    for c in clips:
        h_gen = generator.joint_rotation(generated[c.start : c.stop], hips)
        h_unit = generator.joint_rotation(c.features, hips)
        s_unit = generator.joint_rotation(c.features, spine)
        torso = quat_multiply(quat_conjugate(quat_heading(h_unit)), quat_multiply(h_unit, s_unit))  # heading-relative
        s = quat_multiply(quat_conjugate(h_gen), quat_multiply(quat_heading(h_gen), torso))
        feats = generator.with_joint_rotation(c.features, spine, s)
        a, b = c.core
        out[a:b, joint_channels(spine)] = feats[a - c.start : b - c.start, joint_channels(spine)]
        turned.append(replace(c, features=feats))
    return out, turned
