import json

import numpy as np
import pytest

from gesticulate.library.build import BuildConfig, build, by_meaning, describe, with_mirrors
from gesticulate.library.draft import Draft
from gesticulate.library.store import LIBRARY_DIR, load_library
from gesticulate.library.texts import LibraryTexts, TypeText
from tests.conftest import smooth_motion


def test_mirrors_swap_side_and_motion_and_types_go_by_meaning(skeleton):
    m = smooth_motion(skeleton, frames=10)
    drafts = [Draft("WAVE_LEFT_HAND", m, "bandai", "o", "v", "left", True), Draft("BOW", m, "bandai", "o2", "v", "both", False),
              Draft("BEAT", m, "labanotation", "o3", "v", "both", True)]
    out = with_mirrors(drafts)
    assert len(out) == 5
    assert (out[4].type, out[4].side, out[4].mirrored) == ("BEAT", "both", True)
    twin = out[3]
    assert (twin.type, twin.side, twin.mirrored) == ("WAVE_RIGHT_HAND", "right", True)
    np.testing.assert_allclose(twin.motion.positions()[:, 0, 0], -m.positions()[:, 0, 0])
    pool = tuple(f"Sentence {i}." for i in range(8))
    types = {"HELLO": TypeText("HELLO", "Waves.", ("hello",), ("WAVE_LEFT_HAND", "WAVE_RIGHT_HAND"), pool),
             "THANKS": TypeText("THANKS", "Bows.", ("thanks",), ("BOW",), pool),
             "IMPORTANT": TypeText("IMPORTANT", "Beats.", ("key",), ("BEAT",), pool)}
    texts = LibraryTexts(types, aliases={a: t.name for t in types.values() for a in t.merged})
    units = describe(by_meaning(out, texts), texts)
    assert [u.id for u in units] == ["1_HELLO", "2_THANKS", "3_IMPORTANT", "4_HELLO", "5_IMPORTANT"]
    assert units[3].side == "right" and units[0].side == "left"
    assert units[0].sentences != units[3].sentences  # the second HELLO unit starts elsewhere in the pool
    with pytest.raises(KeyError, match="WAVE"):
        by_meaning([Draft("WAVE", m, "bandai", "o", "v", "left", True)], texts)


def test_rebuild_reproduces_the_committed_units(tmp_path, data_root):
    """Authored units come first, so a build of that source alone must give exactly the
    committed library's first units and frames (speech aside); test_labanotation checks
    the next block the same way."""
    committed = load_library()
    result = build(BuildConfig(data_root, out_dir=tmp_path, sources=("authored",)))
    rebuilt = load_library(tmp_path)
    assert len(rebuilt) > 0
    for new in rebuilt.units:
        old = committed.get(new.id)
        assert {**old.to_json(), "speech": []} == new.to_json()
    n = sum(u.frames for u in rebuilt.units)
    assert np.array_equal(rebuilt.rotations, committed.rotations[:n])
    assert np.array_equal(rebuilt.root, committed.root[:n])
    assert result["info"]["counts_by_source"]["bandai"] == 0
    doc = json.loads((LIBRARY_DIR / "manifest.json").read_text())
    assert doc["counts_by_source"] == {s: sum(u.source == s for u in committed.units) for s in doc["counts_by_source"]}
