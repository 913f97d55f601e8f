"""Per-client rate limit (for kiosks) and the upload size limit, checked while the body streams in."""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import AsyncGenerator, AsyncIterator, Callable
from dataclasses import dataclass, field

# Clients not seen for a whole window are forgotten once this many are tracked, so memory stays bounded.
_PRUNE_AT = 4096


@dataclass
class RateLimiter:
    """At most `limit` events per client in any `window_s` seconds (a sliding log); limit 0 allows everything."""

    limit: int
    window_s: float
    clock: Callable[[], float] = time.monotonic
    _events: dict[str, deque[float]] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def check(self, client: str) -> int | None:
        """Count one event for `client`; None when allowed, else the seconds to wait (for Retry-After)."""
        if self.limit <= 0:
            return None
        now = self.clock()
        with self._lock:
            if len(self._events) >= _PRUNE_AT:
                self._events = {k: v for k, v in self._events.items() if v and v[-1] > now - self.window_s}
            log = self._events.setdefault(client, deque())
            while log and log[0] <= now - self.window_s:
                log.popleft()
            if len(log) >= self.limit:
                return max(1, math.ceil(log[0] + self.window_s - now))
            log.append(now)
            return None


class BodyTooLarge(Exception):
    """The request body went past the upload limit while streaming in."""


async def limited(chunks: AsyncIterator[bytes], max_bytes: int) -> AsyncGenerator[bytes, None]:
    """Pass the body through, raising `BodyTooLarge` as soon as it exceeds `max_bytes` (nothing more is read)."""
    total = 0
    async for chunk in chunks:
        total += len(chunk)
        if total > max_bytes:
            raise BodyTooLarge
        yield chunk
