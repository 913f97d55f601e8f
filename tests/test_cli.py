import json
import shutil
import subprocess
import sys

from gesticulate.cli import main
from gesticulate.formats.bvh import read_bvh


def test_convert_bandai_take_to_bvh_and_json(data_root, tmp_path):
    src = data_root / "bandai/dataset-1/data/dataset-1_bye_happy_001.bvh"
    assert main(["convert", str(src), "-o", str(tmp_path / "out.bvh")]) == 0
    bvh = read_bvh(tmp_path / "out.bvh")
    assert bvh.skeleton.names[:2] == ("Hips", "Spine") and bvh.skeleton.num_joints == 52
    assert main(["convert", str(src), "-o", str(tmp_path / "out.json")]) == 0
    doc = json.loads((tmp_path / "out.json").read_text())
    assert len(doc["frames"]) == bvh.num_frames


def test_check_retarget_prints_a_table(data_root, tmp_path, capsys):
    small = tmp_path / "data"
    (small / "bandai/dataset-1/data").mkdir(parents=True)
    shutil.copy(data_root / "bandai/dataset-1/data/dataset-1_bow_sad_001.bvh", small / "bandai/dataset-1/data")
    assert main(["check-retarget", "--data", str(small)]) == 0
    out = capsys.readouterr().out
    assert "bandai" in out and "mean cos" in out


def test_missing_input_is_a_clean_error(tmp_path, capsys):
    assert main(["convert", str(tmp_path / "nope.bvh"), "-o", str(tmp_path / "o.bvh")]) == 2
    assert "gesticulate:" in capsys.readouterr().err


def test_runtime_path_does_not_import_torch():
    code = (
        "import sys, gesticulate.server.app, gesticulate.cli, gesticulate.importers.detect;"
        "sys.exit(1 if 'torch' in sys.modules else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
