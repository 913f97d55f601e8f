from gesticulate.library.build import SHEET_TYPES, contact_sheet_units
from gesticulate.library.contact_sheet import draw_sheet, frame_positions
from gesticulate.paths import REPO_ROOT


def test_sheet_units_are_48_different_types(library):
    units = contact_sheet_units(library.units)
    assert len(units) == len(SHEET_TYPES) == 48 == len({u.type for u in units})


def test_draws_a_sheet(tmp_path, library):
    units = contact_sheet_units(library.units)[:2]
    path = tmp_path / "sheet.png"
    draw_sheet([(u.id, library.motion(u.id)) for u in units], path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000
    pos, tips, joints = frame_positions(library.motion(units[0].id), 0)
    assert tips.shape == (len(joints), 3) and pos.shape[0] == library.skeleton.num_joints


def test_committed_sheet_exists():
    assert (REPO_ROOT / "docs" / "images" / "library_contact_sheet.png").is_file()
