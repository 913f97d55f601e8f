"""Build the gesture library from its three sources, deterministically.

authored hand shapes and scores + Labanotation scores + Bandai takes -> mirrored variants
of the one-sided units -> types by meaning (the sources' own type names merged as
``data/types.txt`` says) -> flip check -> numbered, described units -> ``models/library``.
Nothing here is random; units are ordered by source, type and origin, and the store's
files are written with fixed timestamps, so a rebuild gives the same bytes.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gesticulate.library.authored import authored_drafts
from gesticulate.library.bandai import bandai_drafts, mapped_steps
from gesticulate.library.draft import Draft
from gesticulate.library.labanotation import labanotation_drafts
from gesticulate.library.quality import FLIP_BOUND_DEG, is_clean
from gesticulate.library.scores import score_drafts
from gesticulate.library.store import LIBRARY_DIR, LICENCES, GestureUnit, save_library
from gesticulate.library.texts import LibraryTexts, load_texts, problems, swap_sides
from gesticulate.motion.motion import Motion, mirror
from gesticulate.skeleton import canonical_skeleton

SOURCES = ("authored", "labanotation", "bandai")
_SIDE_SWAP = {"left": "right", "right": "left"}


@dataclass
class BuildConfig:
    data_root: Path
    out_dir: Path = LIBRARY_DIR
    audio_dir: Path | None = None  # None: no speech synthesis
    sources: tuple[str, ...] = SOURCES  # a prefix of SOURCES numbers its units as the full build does
    measure_bandai_steps: bool = True
    strict_texts: bool = True  # refuse to build while the texts break their rules (texts.problems)


def mirrored(draft: Draft) -> Draft:
    return Draft(swap_sides(draft.type), mirror(draft.motion), draft.source, draft.origin,
                 f"{draft.variant}, mirrored left-right", _SIDE_SWAP.get(draft.side, draft.side), True, True)


def with_mirrors(drafts: list[Draft]) -> list[Draft]:
    """Every asymmetric unit also as its left-right mirror image."""
    return list(drafts) + [mirrored(d) for d in drafts if d.asymmetric]


def by_meaning(drafts: list[Draft], texts: LibraryTexts) -> list[Draft]:
    """Each draft under the type its source's type name means (``WAVE_LEFT_HAND`` -> ``HELLO``)."""
    return [Draft(texts.meaning_of(d.type), d.motion, d.source, d.origin, d.variant, d.side, d.asymmetric, d.mirrored)
            for d in drafts]


def order_key(d: Draft) -> tuple:
    return (SOURCES.index(d.source), d.type, d.origin, d.variant, d.mirrored)


def describe(drafts: list[Draft], texts: LibraryTexts) -> list[GestureUnit]:
    """Number the drafts ``N_TYPE`` and give each its texts (sentence subsets rotate per variant)."""
    seen: Counter[str] = Counter()
    units = []
    for n, d in enumerate(drafts, start=1):
        text = texts.types[d.type]
        k = seen[d.type]
        seen[d.type] += 1
        description = f"{text.description} ({d.variant})"
        sentences = texts.sentences_for(d.type, k, seconds=d.motion.duration)
        units.append(GestureUnit(
            id=f"{n}_{d.type}", type=d.type, description=description, sentences=sentences, keywords=text.keywords,
            source=d.source, licence=LICENCES[d.source], origin=d.origin, variant=d.variant, side=d.side,
            mirrored=d.mirrored, fps=float(d.motion.fps), frames=d.motion.num_frames,
        ))
    return units


def rounded(motion: Motion) -> Motion:
    """Rounded before storing so float noise cannot change the bytes between machines."""
    return Motion(motion.skeleton, motion.fps, np.round(motion.root_positions, 3), np.round(motion.rotations, 5),
                  dict(motion.meta))


def build(cfg: BuildConfig) -> dict:
    t0 = time.perf_counter()
    texts = load_texts()
    issues = problems(texts)
    if cfg.strict_texts and issues:
        raise ValueError("the library's texts break their rules:\n  " + "\n  ".join(issues[:20]))
    sk = canonical_skeleton()
    drafts: list[Draft] = []
    if "authored" in cfg.sources:
        drafts += authored_drafts(sk) + score_drafts(sk)
    if "labanotation" in cfg.sources:
        drafts += labanotation_drafts(sk, cfg.data_root / "labanotation")
    if "bandai" in cfg.sources:
        drafts += bandai_drafts(cfg.data_root)
    drafts = sorted(by_meaning(with_mirrors(drafts), texts), key=order_key)
    rejected = [f"{d.origin} ({d.variant})" for d in drafts if not is_clean(d.motion)]
    drafts = [d for d in drafts if is_clean(d.motion)]
    units = describe(drafts, texts)
    motions = [rounded(d.motion) for d in drafts]

    info: dict = {}
    if cfg.audio_dir is not None:
        from gesticulate.library.speech import VOICES, espeak_version, synthesise_units

        speech = synthesise_units(units, cfg.audio_dir)
        units = [GestureUnit(**{**u.__dict__, "speech": tuple(speech[u.id])}) for u in units]
        info["speech"] = {"engine": f"espeak-ng {espeak_version()}", "voices": [[v.name, v.pitch] for v in VOICES],
                          "audio": "regenerated by the build into build/library-audio/ (not committed)"}

    info |= {
        "types": len({u.type for u in units}),
        "text_problems": issues,
        "flip_bound_deg": FLIP_BOUND_DEG,
        "rejected_by_flip_check": rejected,
        "counts_by_source": {s: sum(u.source == s for u in units) for s in SOURCES},
    }
    if cfg.measure_bandai_steps and "bandai" in cfg.sources:
        info["bandai_rotation_step_p999_deg"] = round(bandai_step_percentile(cfg.data_root, 99.9), 2)
    placed = save_library(units, motions, cfg.out_dir, info)
    return {"units": placed, "info": info, "seconds": time.perf_counter() - t0}


def bandai_step_percentile(data_root: Path, q: float) -> float:
    """The flip statistic over every Bandai take (all contents, not only the library's)."""
    from gesticulate.importers.catalog import find_takes

    steps = [mapped_steps(t.load()) for t in find_takes(data_root) if t.source == "bandai"]
    return float(np.percentile(np.concatenate(steps), q))


# The contact sheet's 48 types: hand shapes first, then the gestures speech needs most.
SHEET_TYPES = (
    "FINGERS_ONE", "FINGERS_TWO", "FINGERS_THREE", "FINGERS_FIVE", "FINGERS_TEN", "GOOD", "BAD", "OKAY",
    "ME", "YOU", "UP_THERE", "STRONG", "I_DONT_KNOW", "A_LITTLE_BIT", "VICTORY", "STOP",
    "CALM_DOWN", "WE", "THEY", "ALL", "TOGETHER", "BETWEEN", "APART", "UP",
    "DOWN", "BEFORE", "LATER", "MAYBE", "EXACTLY", "IMPORTANT", "NO", "WAIT",
    "GIVE", "TAKE", "AROUND", "SMALL", "BIG", "TALL", "QUIET", "HEAR",
    "PHONE", "REMEMBER", "HOPE", "LOVE", "HOUSE", "ZERO", "HELLO", "THANKS",
)


def contact_sheet_units(units: list[GestureUnit]) -> list[GestureUnit]:
    first: dict[str, GestureUnit] = {}
    for u in units:
        first.setdefault(u.type, u)
    return [first[t] for t in SHEET_TYPES if t in first]
