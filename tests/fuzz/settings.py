"""The one hypothesis profile of the fuzz tests: reproducible and bounded."""

from __future__ import annotations

from hypothesis import HealthCheck, settings


def fuzz_settings(max_examples: int) -> settings:
    # Deterministic for CI. No per-example deadline: on a machine busy with other jobs an example once
    # took over 15 s and a deadline turns that into a flaky failure; blow-ups are caught by explicit
    # bounds instead (a timed BVH regression test, the decoder's output-size check).
    return settings(
        max_examples=max_examples,
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
