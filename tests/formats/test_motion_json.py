import json

import jsonschema
import numpy as np
import pytest

from gesticulate.formats.motion_json import motion_from_json, motion_to_json
from gesticulate.paths import SHARED_DIR
from tests.conftest import smooth_motion


def _check_against_schema(doc: dict) -> None:
    schema = json.loads((SHARED_DIR / "motion.schema.json").read_text())
    jsonschema.validate(doc, schema)


def test_json_round_trip_and_schema(skeleton):
    m = smooth_motion(skeleton, frames=10)
    doc = json.loads(json.dumps(motion_to_json(m, words=[{"word": "hi", "start": 0.0, "end": 0.2}], gamma=0.3)))
    _check_against_schema(doc)
    assert doc["joints"] == list(skeleton.names) and len(doc["frames"]) == 10
    back = motion_from_json(doc, skeleton)
    np.testing.assert_allclose(back.positions(), m.positions(), atol=1e-2)


@pytest.mark.parametrize(
    "mutate",
    [
        lambda d: d.update(format="other"),
        lambda d: d.update(joints=["NoSuchJoint"] * len(d["joints"])),
        lambda d: d["frames"][0].update(q=[[0, 0, 0]]),
        lambda d: d["frames"][0].pop("root"),
    ],
)
def test_bad_documents_are_rejected(skeleton, mutate):
    doc = motion_to_json(smooth_motion(skeleton, frames=3))
    mutate(doc)
    with pytest.raises(ValueError):
        motion_from_json(doc, skeleton)
