"""Server test fixtures: a private take folder, real speech, an app factory, and the bad-input recorder."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from gesticulate.paths import default_data_root
from gesticulate.server.app import create_app
from gesticulate.server.settings import Settings
from tests.server.helpers import SENTENCE, SHARED_UPLOAD_LIMIT, espeak


@pytest.fixture(scope="session", autouse=True)
def _private_home(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """No test writes into the user's real take folder, whatever Settings() it builds."""
    old = os.environ.get("GESTICULATE_HOME")
    os.environ["GESTICULATE_HOME"] = str(tmp_path_factory.mktemp("gesticulate-home"))
    yield
    if old is None:
        os.environ.pop("GESTICULATE_HOME", None)
    else:
        os.environ["GESTICULATE_HOME"] = old


@pytest.fixture(scope="session")
def speech() -> bytes:
    """espeak-ng saying `SENTENCE` (about 2.8 s)."""
    return espeak(SENTENCE)


def _started(tmp_path_factory: pytest.TempPathFactory, **overrides: Any) -> TestClient:
    root = tmp_path_factory.mktemp("server")
    dist = root / "dist"
    dist.mkdir()
    (dist / "index.html").write_text("<!doctype html><title>Gesticulate</title>")
    settings = Settings(**{"home": root / "home", "data_root": root / "no-data", "frontend_dist": dist, "workers": 1,
                           **overrides})
    client = TestClient(create_app(settings))
    client.__enter__()  # runs the lifespan: the pool's threads start
    return client


@pytest.fixture(scope="session")
def shared_client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    """One app for most tests (each app starts worker processes that load the models, ~10 s): 2 workers, queue 32,
    8 MB uploads, the real data folder when there is one."""
    client = _started(tmp_path_factory, workers=2, queue_size=32, max_upload_bytes=SHARED_UPLOAD_LIMIT,
                      data_root=default_data_root())
    yield client
    client.__exit__(None, None, None)


@pytest.fixture(scope="module")
def app_client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Callable[..., TestClient]]:
    """Build started clients of `create_app(Settings(...))` on a fresh take folder; all closed after the module."""
    opened: list[TestClient] = []

    def make(**overrides: Any) -> TestClient:
        opened.append(_started(tmp_path_factory, **overrides))
        return opened[-1]

    yield make
    for client in opened:
        client.__exit__(None, None, None)


@pytest.fixture(scope="session")
def record_response() -> Iterator[Callable[[str, Any], None]]:
    """Note each bad input's answer; with GESTICULATE_RESPONSES_OUT set they are written there (docs/RELIABILITY.md)."""
    rows: list[dict[str, Any]] = []

    def record(row: str, response: Any) -> None:
        try:
            detail = response.json().get("detail")
        except ValueError:
            detail = response.text[:120]
        rows.append({"input": row, "status": response.status_code, "detail": detail,
                     "retry_after": response.headers.get("retry-after")})

    yield record
    out = os.environ.get("GESTICULATE_RESPONSES_OUT")
    if out:
        Path(out).write_text(json.dumps(rows, indent=1, ensure_ascii=False) + "\n")
