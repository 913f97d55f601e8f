import json

import numpy as np

from gesticulate.library.build import BuildConfig, build, describe, with_mirrors
from gesticulate.library.draft import Draft
from gesticulate.library.store import LIBRARY_DIR, load_library
from gesticulate.library.texts import swap_sides
from tests.conftest import smooth_motion


def test_mirrors_swap_type_side_and_motion(skeleton):
    m = smooth_motion(skeleton, frames=10)
    drafts = [Draft("WAVE_LEFT_HAND", m, "bandai", "o", "v", "left", True), Draft("BOW", m, "bandai", "o2", "v", "both", False),
              Draft("BEAT", m, "labanotation", "o3", "v", "both", True)]
    out = with_mirrors(drafts)
    assert len(out) == 5
    assert (out[4].type, out[4].side, out[4].mirrored) == ("BEAT", "both", True)
    twin = out[3]
    assert (twin.type, twin.side, twin.mirrored) == ("WAVE_RIGHT_HAND", "right", True)
    np.testing.assert_allclose(twin.motion.positions()[:, 0, 0], -m.positions()[:, 0, 0])
    units = describe(out)
    assert [u.id for u in units] == ["1_WAVE_LEFT_HAND", "2_BOW", "3_BEAT", "4_WAVE_RIGHT_HAND", "5_BEAT"]
    assert units[3].sentences == tuple(swap_sides(s) for s in units[0].sentences)
    assert not any("right side" in s for s in units[0].sentences)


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
