"""The per-client rate limit and the streaming body counter."""

from __future__ import annotations

import asyncio

import pytest

from gesticulate.server.limits import BodyTooLarge, RateLimiter, limited


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def test_rate_limit_per_client_with_a_sliding_window():
    clock = Clock()
    limiter = RateLimiter(2, 60.0, clock)
    assert limiter.check("a") is None and limiter.check("a") is None
    clock.now += 10
    assert limiter.check("a") == 50  # the first event leaves the window 50 s from now
    assert limiter.check("b") is None  # other clients are not affected
    clock.now += 50
    assert limiter.check("a") is None


def test_rate_limit_off():
    limiter = RateLimiter(0, 60.0)
    assert all(limiter.check("a") is None for _ in range(1000))


def _collect(chunks, limit):
    async def source():
        for c in chunks:
            yield c

    async def run():
        return [c async for c in limited(source(), limit)]

    return asyncio.run(run())


def test_body_counter():
    assert _collect([b"ab", b"cd"], 4) == [b"ab", b"cd"]
    with pytest.raises(BodyTooLarge):
        _collect([b"ab", b"cd", b"e"], 4)
