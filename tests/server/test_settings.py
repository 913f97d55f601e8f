"""Settings: defaults, environment variables, the take folder's location."""

from __future__ import annotations

from pathlib import Path

import pytest

from gesticulate.server.settings import Settings, default_home


def test_take_folder_defaults_to_the_user_data_dir():
    assert default_home({"HOME": "/h"}) == Path.home() / ".local/share/gesticulate"
    assert default_home({"XDG_DATA_HOME": "/x"}) == Path("/x/gesticulate")
    assert default_home({"XDG_DATA_HOME": "/x", "GESTICULATE_HOME": "/g"}) == Path("/g")


def test_defaults():
    s = Settings.from_env({})
    assert s.max_seconds == 300 and s.max_upload_bytes == 64 * 2**20
    assert s.cors_origins == () and s.rate_limit == 0 and s.workers >= 1 and s.queue_size >= 1


def test_environment_overrides_and_flags_win():
    env = {"GESTICULATE_HOME": "/tmp/k", "GESTICULATE_WORKERS": "3", "GESTICULATE_QUEUE_SIZE": "0",
           "GESTICULATE_MAX_SECONDS": "60", "GESTICULATE_MAX_UPLOAD_BYTES": "1000",
           "GESTICULATE_CORS_ORIGINS": "http://a.example, http://b.example", "GESTICULATE_RATE_LIMIT": "5",
           "GESTICULATE_RATE_WINDOW": "30"}
    s = Settings.from_env(env, workers=1)
    assert s.home == Path("/tmp/k") and s.workers == 1 and s.queue_size == 0 and s.max_seconds == 60.0
    assert s.max_upload_bytes == 1000 and s.cors_origins == ("http://a.example", "http://b.example")
    assert (s.rate_limit, s.rate_window_s) == (5, 30.0)


@pytest.mark.parametrize(("name", "value"), [("GESTICULATE_WORKERS", "many"), ("GESTICULATE_WORKERS", "0"),
                                             ("GESTICULATE_MAX_SECONDS", "-1")])
def test_bad_values_are_clear_errors(name, value):
    with pytest.raises(ValueError, match=r"GESTICULATE_WORKERS|workers|max_seconds"):
        Settings.from_env({name: value})
