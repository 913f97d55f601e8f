import json

import jsonschema
import pytest

from gesticulate.formats.bvh import format_bvh
from gesticulate.paths import SHARED_DIR
from tests.conftest import smooth_motion


@pytest.fixture(scope="module")
def client(data_root, shared_client):
    """The shared app: it serves the real data folder (`data_root` skips these tests where there is none)."""
    return shared_client


def test_health(client):
    assert client.get("/api/health").json()["status"] == "ok"


def test_samples_and_their_motion_follow_the_schema(client):
    samples = client.get("/api/samples").json()
    assert len(samples) == 385
    first = samples[0]
    assert {"id", "source", "name", "style", "frames", "fps", "duration"} <= set(first)
    doc = client.get(f"/api/samples/{first['id']}/motion").json()
    jsonschema.validate(doc, json.loads((SHARED_DIR / "motion.schema.json").read_text()))
    assert len(doc["frames"]) == first["frames"]
    assert doc["fps"] == 30


def test_unknown_sample_is_404(client):
    assert client.get("/api/samples/nope/motion").status_code == 404
    assert client.get("/api/samples/..%2F..%2Fetc%2Fpasswd/motion").status_code == 404


def test_import_bvh_upload(client, skeleton):
    text = format_bvh(smooth_motion(skeleton, frames=8))
    r = client.post("/api/import/bvh", files={"file": ("take.bvh", text, "application/octet-stream")})
    assert r.status_code == 200
    assert len(r.json()["frames"]) == 8


@pytest.mark.parametrize(
    ("payload", "status"),
    [
        (b"", 400),
        (b"hello, not a bvh", 422),
        (b"HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n", 422),
    ],
)
def test_bad_uploads_get_a_clear_message(client, payload, status):
    r = client.post("/api/import/bvh", files={"file": ("x.bvh", payload, "application/octet-stream")})
    assert r.status_code == status
    assert isinstance(r.json()["detail"], str) and "Traceback" not in r.text


def test_frontend_is_served(client):
    assert "Gesticulate" in client.get("/").text


def test_library_lists_units_and_serves_their_motion(client):
    units = client.get("/api/library").json()
    assert len(units) >= 400
    three = next(u for u in units if u["type"] == "FINGERS_THREE")
    assert len(three["sentences"]) >= 4 and three["description"]
    doc = client.get(f"/api/library/{three['id']}").json()
    jsonschema.validate(doc, json.loads((SHARED_DIR / "motion.schema.json").read_text()))
    assert len(doc["frames"]) == three["frames"]
    assert client.get("/api/library/NOPE").status_code == 404


def test_idle_motion_is_served_as_motion_json(shared_client) -> None:
    r = shared_client.get("/api/idle")
    assert r.status_code == 200, r.text
    doc = r.json()
    assert doc["fps"] == 30 and len(doc["frames"]) == 420 and doc["meta"]["name"] == "idle"
