"""Schemathesis against the app's own OpenAPI schema, in process (ASGI), bounded in examples and time.

Generated requests, valid and invalid by the schema, to every operation: each answer must be no server
error, with a status code, content type and body that the schema declares. Derandomized with no
example database, so each run tries the same requests.
"""

from __future__ import annotations

import time

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode
from schemathesis.checks import (
    content_type_conformance,
    not_a_server_error,
    response_schema_conformance,
    status_code_conformance,
)

CHECKS = [not_a_server_error, status_code_conformance, content_type_conformance, response_schema_conformance]
EXAMPLES = 8
BUDGET_S = 60.0


@pytest.fixture(scope="module")
def api_schema(shared_client):
    return schemathesis.openapi.from_asgi("/openapi.json", shared_client.app)


@pytest.mark.parametrize("mode", [GenerationMode.POSITIVE, GenerationMode.NEGATIVE])
def test_api_answers_follow_the_schema(api_schema, mode):
    operations = [result.ok() for result in api_schema.get_all_operations()]
    assert {op.label for op in operations} >= {"POST /api/takes", "GET /api/takes/{take_id}", "GET /api/health"}
    t0 = time.monotonic()
    fuzzed = set()
    for op in operations:

        @given(case=op.as_strategy(mode))
        @settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                  suppress_health_check=list(HealthCheck))
        def run(case):
            case.call_and_validate(checks=CHECKS)

        try:
            run()
            fuzzed.add(op.label)
        except Unsatisfiable:
            # No invalid request exists for an operation whose inputs are all free text (a take id is any string).
            assert mode == GenerationMode.NEGATIVE, op.label
        assert time.monotonic() - t0 < BUDGET_S, f"fuzzing ran past {BUDGET_S:g} s (at {op.label})"
    must = {"POST /api/takes", "POST /api/import/bvh"}
    if mode == GenerationMode.POSITIVE:
        must |= {"GET /api/takes/{take_id}/motion", "GET /api/takes/{take_id}/events", "DELETE /api/takes/{take_id}"}
    assert must <= fuzzed
