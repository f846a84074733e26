"""Per-key request-rate limits: a token bucket in this API process, or a window shared through Redis.

With ``redis_url`` set every API process counts against the same per-key window, so ``--workers N`` or several
API containers do not multiply the limit.
"""

from __future__ import annotations

import math
import threading
import time


class TokenBuckets:
    """``per_minute`` requests per key, refilled continuously, bursting up to ``per_minute``."""

    def __init__(self, per_minute: int, clock=time.monotonic) -> None:
        self.capacity = float(per_minute)
        self.refill_per_s = per_minute / 60.0
        self.clock = clock
        self._buckets: dict[str, tuple[float, float]] = {}
        self._lock = threading.Lock()

    def take(self, key: str) -> float:
        """Spend one token; 0.0 if allowed, else the seconds until one is available."""
        now = self.clock()
        with self._lock:
            tokens, last = self._buckets.get(key, (self.capacity, now))
            tokens = min(self.capacity, tokens + (now - last) * self.refill_per_s)
            if tokens >= 1.0:
                self._buckets[key] = (tokens - 1.0, now)
                return 0.0
            self._buckets[key] = (tokens, now)
            return (1.0 - tokens) / self.refill_per_s


def retry_after_header(seconds: float) -> dict[str, str]:
    return {"Retry-After": str(max(1, math.ceil(seconds)))}


class RedisWindows:
    """``per_minute`` requests per key per clock minute, counted in Redis (one INCR per request)."""

    def __init__(self, url: str, prefix: str, per_minute: int, clock=time.time) -> None:
        import redis

        self.client = redis.Redis.from_url(url, socket_timeout=2, socket_connect_timeout=2)
        self.prefix, self.limit, self.clock = prefix, per_minute, clock
        self.fallback = TokenBuckets(per_minute)

    def take(self, key: str) -> float:
        import redis

        now = self.clock()
        window = int(now // 60)
        name = f"{self.prefix}rate:{key}:{window}"
        try:
            pipe = self.client.pipeline()
            pipe.incr(name)
            pipe.expire(name, 61)
            count, _ = pipe.execute()
        except redis.RedisError:
            return self.fallback.take(key)  # Redis down: keep limiting, per process
        if count <= self.limit:
            return 0.0
        return (window + 1) * 60 - now
