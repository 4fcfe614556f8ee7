"""A short-lived cache of API-key lookups, so polling does not query the keys table each time.

Entries live ``ttl_s`` seconds: a key created or revoked (by ``duplex keys``, in any process)
takes effect within that time.
"""

from __future__ import annotations

import hashlib
import threading
import time
from dataclasses import dataclass

KEY_CACHE_TTL_S = 2.0
"""How long a lookup is trusted: the most a revoked key is still accepted."""


@dataclass(frozen=True)
class CachedKey:
    key_id: str
    tenant: str
    is_admin: bool


class KeyCache:
    def __init__(self, ttl_s: float = KEY_CACHE_TTL_S) -> None:
        self.ttl_s = ttl_s
        self._lock = threading.Lock()
        self._keys: dict[str, tuple[float, CachedKey | None]] = {}

    @staticmethod
    def _digest(secret: str) -> str:
        return hashlib.sha256(secret.encode()).hexdigest()

    def get_key(self, secret: str) -> tuple[bool, CachedKey | None]:
        """Return (found in cache, the key or None for a known-bad secret)."""
        now = time.monotonic()
        with self._lock:
            entry = self._keys.get(self._digest(secret))
        if entry is None or now - entry[0] > self.ttl_s:
            return False, None
        return True, entry[1]

    def put_key(self, secret: str, key: CachedKey | None) -> None:
        with self._lock:
            if len(self._keys) > 10_000:
                self._keys.clear()  # bounded: a flood of random secrets cannot grow it
            self._keys[self._digest(secret)] = (time.monotonic(), key)
