"""Same-origin by default, CORS when configured, the per-client rate limit, safe content types."""

from __future__ import annotations

import pytest

from tests.server.helpers import SENTENCE, post_take, wait_finished

KIOSK = "http://kiosk.example"


@pytest.fixture(scope="module")
def plain(shared_client):
    return shared_client


@pytest.fixture(scope="module")
def kiosk(app_client):
    return app_client(cors_origins=(KIOSK,), rate_limit=2, rate_window_s=60.0, queue_size=4)


def _preflight(client):
    return client.options("/api/takes", headers={"Origin": KIOSK, "Access-Control-Request-Method": "POST"})


def test_no_cors_by_default(plain):
    r = plain.get("/api/health", headers={"Origin": "http://evil.example"})
    assert "access-control-allow-origin" not in r.headers
    assert "access-control-allow-origin" not in _preflight(plain).headers


def test_cors_when_configured(kiosk):
    r = kiosk.get("/api/health", headers={"Origin": KIOSK})
    assert r.headers["access-control-allow-origin"] == KIOSK
    pre = _preflight(kiosk)
    assert pre.status_code == 200 and pre.headers["access-control-allow-origin"] == KIOSK
    other = kiosk.get("/api/health", headers={"Origin": "http://evil.example"})
    assert "access-control-allow-origin" not in other.headers


def test_rate_limit_when_configured(kiosk, speech, record_response):
    ids = [post_take(kiosk, speech, transcript=SENTENCE) for _ in range(2)]
    assert [r.status_code for r in ids] == [202, 202]
    third = post_take(kiosk, speech, transcript=SENTENCE)
    record_response("3rd take within a minute (rate limit 2 per 60 s)", third)
    assert third.status_code == 429
    assert 1 <= int(third.headers["retry-after"]) <= 60 and "too many takes" in third.json()["detail"]
    assert kiosk.get("/api/health").status_code == 200  # only making takes is limited
    for r in ids:
        assert wait_finished(kiosk, r.json()["id"])["status"] == "done"


def test_no_rate_limit_by_default(plain, speech):
    ids = [post_take(plain, speech, transcript=SENTENCE) for _ in range(3)]
    assert [r.status_code for r in ids] == [202, 202, 202]
    for r in ids:
        assert wait_finished(plain, r.json()["id"])["status"] == "done"


def test_every_answer_forbids_content_sniffing(plain):
    for path in ("/api/health", "/api/takes", "/api/takes/nope", "/"):
        assert plain.get(path).headers["x-content-type-options"] == "nosniff"


def test_a_file_name_never_becomes_a_path(plain, speech):
    r = post_take(plain, speech, filename="../../../../tmp/evil;rm -rf ~.sh", transcript=SENTENCE)
    take = r.json()
    assert take["filename"] == "evil;rm -rf ~.sh"
    home = plain.app.state.settings.home
    assert sorted(p.name for p in (home / "takes" / take["id"]).iterdir()) == ["audio.wav"]
    assert wait_finished(plain, take["id"])["status"] == "done"
    assert sorted(p.name for p in (home / "takes" / take["id"]).iterdir()) == ["audio.wav", "motion.json", "take.bvh"]
