"""Fixtures for the library tests: the committed library, a poser on the canonical skeleton."""

from __future__ import annotations

import pytest

from gesticulate.library.pose import Poser
from gesticulate.library.store import LIBRARY_DIR, GestureLibrary, load_library


@pytest.fixture(scope="session")
def library() -> GestureLibrary:
    if not (LIBRARY_DIR / "manifest.json").is_file():
        pytest.skip("models/library is not built (gesticulate library build)")
    return load_library()


@pytest.fixture(scope="session")
def poser(skeleton) -> Poser:
    return Poser(skeleton)
