"""The committed library (models/library) meets the issue's numbers."""

import re
from collections import Counter

import numpy as np
import pytest

from gesticulate.library.quality import FLIP_BOUND_DEG, rotation_steps
from gesticulate.library.speech import VOICES, espeak_available, espeak_version, synthesise
from gesticulate.library.store import LIBRARY_DIR, LICENCES


def test_size_and_variety(library):
    types = library.types()
    assert len(library) >= 400
    assert len(types) >= 120
    assert all(sum(u.type == t for u in library.units) >= 2 for t in types)
    assert len(library) / len(types) >= 2.0
    assert set(Counter(u.source for u in library.units)) == {"authored", "labanotation", "bandai"}
    size = sum(p.stat().st_size for p in LIBRARY_DIR.iterdir() if p.name in ("manifest.json", "motions.npz"))
    assert size <= 30 * 2**20


def test_ids_texts_and_licences(library):
    for n, u in enumerate(library.units, start=1):
        assert re.fullmatch(r"\d+_[A-Z_]+", u.id) and u.id == f"{n}_{u.type}"
        assert len(set(u.sentences)) >= 4 and u.description and u.keywords
        assert u.licence == LICENCES[u.source]
        assert u.fps == 30.0 and abs(u.duration - u.frames / 30.0) < 1e-9


def test_every_motion_is_finite_and_free_of_flips(library):
    worst = 0.0
    for u in library.units:
        m = library.motion(u.id)
        assert np.all(np.isfinite(m.rotations)) and np.all(np.isfinite(m.root_positions)), u.id
        worst = max(worst, float(rotation_steps(m.rotations).max()))
    assert worst <= FLIP_BOUND_DEG


def test_asymmetric_units_have_mirrored_twins(library):
    originals = {(u.origin, u.variant) for u in library.units if not u.mirrored}
    one_sided = {(u.origin, u.variant) for u in library.units if u.side in ("left", "right") and not u.mirrored}
    twins = Counter((u.origin, u.variant.removesuffix(", mirrored left-right")) for u in library.units if u.mirrored)
    assert set(twins) <= originals and max(twins.values()) == 1
    assert one_sided <= set(twins)
    # Two-armed or head-only Labanotation scores that are not mirror-symmetric are mirrored too.
    assert any(u.side in ("both", "none") and u.source == "labanotation" for u in library.units if u.mirrored)
    waves = [u for u in library.units if u.mirrored and "wave-left-hand" in u.origin]
    # Mirror images are one type: the hand is chosen at placement.
    assert waves and all(u.type == "HELLO" and u.side == "right" for u in waves)
    first = waves[0]
    twin = next(u for u in library.units if not u.mirrored and u.origin == first.origin)
    assert twin.type == first.type and twin.side == "left"
    a, b = library.motion(first.id).positions(), library.motion(twin.id).positions()
    perm = list(library.skeleton.mirror)
    np.testing.assert_allclose(a[:, :, 0], -b[:, perm, 0], atol=0.6)


def test_speech_lasts_as_long_as_the_motion(library):
    voices = Counter()
    for u in library.units:
        assert [s.sentence for s in u.speech] == list(range(len(u.sentences))), u.id
        for s in u.speech:
            assert abs(s.seconds - u.duration) <= 0.1 * u.duration, (u.id, s)
            voices[(s.voice, s.pitch)] += 1
    assert len(voices) >= 3 and set(voices) <= {(v.name, v.pitch) for v in VOICES}


def test_speech_regenerates_as_the_manifest_says(library, tmp_path):
    """Speech is rebuilt, not committed: espeak-ng re-speaks a sample of sentences with the
    manifest's settings, and each lasts what the manifest says and matches its motion."""
    if not espeak_available():
        pytest.skip("espeak-ng is not installed")
    if library.info["speech"]["engine"] != f"espeak-ng {espeak_version()}":
        pytest.skip("another espeak-ng version speaks at other lengths")
    voices = {(v.name, v.pitch): v for v in VOICES}
    for u in library.units[::53]:
        for s in u.speech:
            seconds = synthesise(u.sentences[s.sentence], voices[(s.voice, s.pitch)], s.rate, s.gap, tmp_path / "s.wav")
            assert abs(seconds - s.seconds) < 2e-3, (u.id, s)
            assert abs(seconds - u.duration) <= 0.1 * u.duration, (u.id, s)
