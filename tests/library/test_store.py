import subprocess
import sys

import numpy as np
import pytest

from gesticulate.library.store import GestureLibrary, GestureUnit, Speech, load_library, save_library
from tests.conftest import smooth_motion


def _unit(i: int, frames: int) -> GestureUnit:
    return GestureUnit(
        id=f"{i}_TEST", type="TEST", description="d", sentences=("a b", "c d", "e f", "g h"), keywords=("k",),
        source="authored", licence="MIT", origin="o", variant="v", side="right", mirrored=False, fps=30.0, frames=frames,
        speech=(Speech(0, "en-us+m3", 40, 150, 0, 1.0),),
    )


def test_round_trip_is_close_and_byte_for_byte_repeatable(tmp_path, skeleton):
    motions = [smooth_motion(skeleton, frames=40, seed=1), smooth_motion(skeleton, frames=25, seed=2)]
    units = [_unit(1, 40), _unit(2, 25)]
    placed = save_library(units, motions, tmp_path / "a", {"note": 1})
    save_library(units, motions, tmp_path / "b", {"note": 1})
    for name in ("manifest.json", "motions.npz"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    assert [u.offset for u in placed] == [0, 40]
    lib = load_library(tmp_path / "a")
    assert lib.rotations.dtype == np.float16 and lib.rotations.shape == (65, skeleton.num_joints, 4)
    assert lib.get("2_TEST") == placed[1]
    m = lib.motion("2_TEST")
    assert m.num_frames == 25 and m.fps == 30.0
    dots = np.abs(np.sum(m.rotations * motions[1].rotations, axis=-1))
    assert dots.min() > 0.99999 - 1e-3
    np.testing.assert_allclose(m.root_positions, motions[1].root_positions, atol=0.07)
    assert lib.info["note"] == 1
    with pytest.raises(KeyError):
        lib.get("3_NOPE")


def test_duplicate_ids_are_refused(skeleton):
    with pytest.raises(ValueError):
        GestureLibrary([_unit(1, 1), _unit(1, 1)], np.zeros((2, 52, 4), np.float16), np.zeros((2, 3), np.float16), skeleton)


def test_loading_needs_no_torch(tmp_path, skeleton):
    save_library([_unit(1, 40)], [smooth_motion(skeleton, frames=40)], tmp_path, {})
    code = ("import sys, pathlib; from gesticulate.library import load_library; "
            f"load_library(pathlib.Path({str(tmp_path)!r})); print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
