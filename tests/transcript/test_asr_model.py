from __future__ import annotations

import os
import re
from dataclasses import replace
from pathlib import Path

import pytest

from gesticulate.transcript.asr_model import (
    DEFAULT_MODEL_DIR,
    STAMP,
    WHISPER_BASE,
    AsrModelError,
    assemble,
    check_folder,
    package_data_dir,
    sha256_of,
    verify_packaged,
)


@pytest.fixture(scope="module")
def assembled() -> Path:
    return assemble(DEFAULT_MODEL_DIR)


def linked_copy(source: Path, dest: Path, *, copy_model: bool = False) -> Path:
    """The model folder again, its small files linked (and model.bin copied when it will be damaged)."""
    dest.mkdir()
    for name in ("config.json", "tokenizer.json", "vocabulary.txt"):
        (dest / name).symlink_to(source / name)
    if copy_model:
        (dest / "model.bin").write_bytes((source / "model.bin").read_bytes())
    else:
        (dest / "model.bin").symlink_to(source / "model.bin")
    return dest


def test_assembled_model_has_the_published_hash(assembled: Path) -> None:
    path = assembled / "model.bin"
    assert path.stat().st_size == WHISPER_BASE.size
    assert sha256_of(path) == WHISPER_BASE.sha256
    assert (assembled / STAMP).read_text().split()[0] == WHISPER_BASE.sha256
    verify_packaged(assembled)  # checked, and the second call is the stamp's


def test_a_mismatching_hash_is_refused_and_nothing_is_left(tmp_path: Path) -> None:
    wrong = replace(WHISPER_BASE, sha256="0" * 64)
    with pytest.raises(AsrModelError, match=r"not the published file.*refusing"):
        assemble(tmp_path / "m", wrong)
    assert not (tmp_path / "m" / "model.bin").exists() and not (tmp_path / "m" / "model.bin.partial").exists()


def test_a_damaged_model_file_is_refused(assembled: Path, tmp_path: Path) -> None:
    folder = linked_copy(assembled, tmp_path / "m", copy_model=True)
    verify_packaged(folder)  # the copy is good
    with (folder / "model.bin").open("r+b") as f:  # one byte changed, size kept: only the hash can tell
        f.seek(WHISPER_BASE.size // 2)
        byte = f.read(1)
        f.seek(-1, os.SEEK_CUR)
        f.write(bytes([byte[0] ^ 0xFF]))
    with pytest.raises(AsrModelError, match=r"sha256 .* not the published .*pocketsphinx"):
        verify_packaged(folder)
    with (folder / "model.bin").open("r+b") as f:
        f.truncate(1000)
    with pytest.raises(AsrModelError, match="1000 bytes"):
        verify_packaged(folder)


def test_missing_folder_and_files_say_what_to_do(tmp_path: Path) -> None:
    with pytest.raises(AsrModelError, match=r"no Whisper model folder.*make asr-model.*--asr pocketsphinx"):
        check_folder(tmp_path / "nowhere")
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "model.bin").write_bytes(b"x")
    with pytest.raises(AsrModelError, match=re.escape("lacks config.json, tokenizer.json, vocabulary.txt or vocabulary.json")):
        check_folder(tmp_path / "m")


def test_the_parts_are_found_without_importing() -> None:
    data = package_data_dir(WHISPER_BASE.packages[0])
    assert (data / WHISPER_BASE.parts[0]).is_file()
    with pytest.raises(AsrModelError, match="pip install no-such-package"):
        package_data_dir("no_such_package")
