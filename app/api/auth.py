"""Who is calling: the auth mode fixed at start-up, API keys (with a short-lived cache of their
lookups) and the per-key rate limit.

Who may call is decided by configuration (``DUPLEX_AUTH``, resolved once at start-up by
``resolve_auth_mode``), never by what the key table holds; ``none`` is also checked per request.
A cached key lookup lives ``KEY_CACHE_TTL_S``: a key created or revoked (by ``duplex keys``, in
any process) takes effect within that time, and polling does not query the keys table each time.
"""

from __future__ import annotations

import hashlib
import ipaddress
import math
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

from starlette.requests import HTTPConnection

from app.api.errors import Forbidden, RateLimited, Unauthorized
from app.config import AuthMode
from app.db import repo

if TYPE_CHECKING:  # the resources object holds this module's key cache and rate limiter
    from app.resources import Resources

ANONYMOUS_TENANT = "default"

RELAY_HEADERS = ("forwarded", "x-forwarded-for", "x-real-ip")
"""Headers a reverse proxy adds: a request carrying one came from elsewhere, whatever its peer."""

KEY_CACHE_TTL_S = 2.0
"""How long a lookup is trusted: the most a revoked key is still accepted."""


class AuthConfigError(ValueError):
    """The auth mode cannot serve the bind address: ``none`` on an address not loopback."""


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a bind or a peer address) is this machine's loopback: ``localhost``,
    127.0.0.0/8, ::1 or an IPv4-mapped 127.x. Other names are not resolved: not loopback."""
    if host == "localhost":
        return True
    try:
        address = ipaddress.ip_address(host)
    except ValueError:
        return False
    if isinstance(address, ipaddress.IPv6Address) and address.ipv4_mapped is not None:
        return address.ipv4_mapped.is_loopback
    return address.is_loopback


def host_name(header: str) -> str | None:
    """The name or address a ``Host`` header value names, lowercased and without its port
    (``[::1]:8000`` gives ``::1``); None when it is not a host (an unbracketed IPv6 address, a
    port that is not digits)."""
    value = header.strip().lower()
    if value.startswith("["):
        name, closed, rest = value[1:].partition("]")
        if not closed or ":" not in name or (rest and not rest.startswith(":")):
            return None
        port = rest[1:]
    else:
        name, _, port = value.partition(":")
    if port and not (port.isascii() and port.isdigit()):
        return None
    return name or None


def is_allowed_host(header: str, allowed: frozenset[str]) -> bool:
    """Whether a ``Host`` header names this machine's loopback (a literal address or
    ``localhost``, not resolved) or one of ``allowed`` (``DUPLEX_ALLOWED_HOSTS``). Under
    ``DUPLEX_AUTH=none`` any other name is a page that rebound its DNS name to 127.0.0.1."""
    name = host_name(header)
    return name is not None and (is_loopback(name) or name in allowed)


def resolve_auth_mode(mode: AuthMode, host: str | None) -> AuthMode:
    """Return the mode (``KEYS`` or ``NONE``) of a server bound to ``host`` (None: not known,
    as under ``uvicorn --factory``). Raise AuthConfigError for ``none`` on an address known
    not to be loopback."""
    local = host is not None and is_loopback(host)
    if mode is AuthMode.AUTO:
        # An unknown bind address is not taken for loopback: fail closed.
        return AuthMode.NONE if local else AuthMode.KEYS
    if mode is AuthMode.NONE and host is not None and not local:
        raise AuthConfigError(
            f"refusing to serve {host} without authentication: DUPLEX_AUTH=none is for a "
            "loopback address only. Set DUPLEX_AUTH=keys (and create a key with 'duplex keys "
            "create --tenant NAME --admin'), or bind 127.0.0.1")
    return mode


@dataclass(frozen=True)
class Caller:
    tenant: str
    is_admin: bool
    key_id: str | None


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


class RateLimiter:
    """Per-key rate limit: a token bucket per API key, in this process."""

    def __init__(self, per_minute: int) -> None:
        self.rate = per_minute / 60.0
        self.capacity = float(per_minute)
        self._buckets: dict[str, tuple[float, float]] = {}
        self._lock = threading.Lock()

    def take(self, key: str) -> float | None:
        """Take one token; return None when allowed, else the seconds until one is free."""
        now = time.monotonic()
        with self._lock:
            tokens, last = self._buckets.get(key, (self.capacity, now))
            tokens = min(self.capacity, tokens + (now - last) * self.rate)
            if tokens >= 1.0:
                self._buckets[key] = (tokens - 1.0, now)
                return None
            self._buckets[key] = (tokens, now)
            return max(math.ceil((1.0 - tokens) / self.rate), 1)


def _unauthorized(detail: str) -> Unauthorized:
    return Unauthorized(detail, headers={"WWW-Authenticate": "Bearer"})


def _require_local_peer(request: HTTPConnection) -> None:
    # Checked on every request: a bind address says nothing of a proxy that relays to it.
    relayed = any(name in request.headers for name in RELAY_HEADERS)
    if relayed or request.client is None or not is_loopback(request.client.host):
        raise Forbidden("this server runs with DUPLEX_AUTH=none: it serves only clients on its "
                        "own machine, never through a proxy; elsewhere use a server with "
                        "DUPLEX_AUTH=keys and an API key")


async def _key_caller(header: str, resources: Resources, cache: KeyCache) -> Caller:
    scheme, _, secret = header.partition(" ")
    secret = secret.strip()
    if scheme.lower() != "bearer" or not secret:
        raise _unauthorized("use 'Authorization: Bearer <api key>'")
    known, cached = cache.get_key(secret)
    if not known:
        async with resources.sessions() as session:
            row = await repo.find_api_key(session, secret)
        cached = None if row is None else CachedKey(row.id, row.tenant, row.is_admin)
        cache.put_key(secret, cached)
    if cached is None:
        raise _unauthorized("unknown or revoked API key")
    return Caller(tenant=cached.tenant, is_admin=cached.is_admin, key_id=cached.key_id)


async def identify(request: HTTPConnection, resources: Resources, keys: KeyCache,
                   limiter: RateLimiter) -> Caller:
    """Identify the caller under the mode fixed at start-up (``app.state.auth_mode``).

    ``keys``: a valid Bearer key, else 401. ``none``: only a loopback peer no proxy relayed
    (else 403), the admin of tenant ``default``; a key it sends is checked and acts for its
    own tenant. The database is asked only when the key cache does not know the answer, in a
    session of its own: most requests then need none. Then the caller's rate limit (429)."""
    mode: AuthMode = request.app.state.auth_mode
    if mode is AuthMode.NONE:
        _require_local_peer(request)
    header = request.headers.get("authorization", "")
    if header:
        caller = await _key_caller(header, resources, keys)
    elif mode is AuthMode.NONE:
        caller = Caller(tenant=ANONYMOUS_TENANT, is_admin=True, key_id=None)
    else:
        raise _unauthorized("an API key is required: send 'Authorization: Bearer <api key>'")
    wait = limiter.take(caller.key_id or f"anon:{request.client.host if request.client else ''}")
    if wait is not None:
        raise RateLimited(f"rate limit of {resources.settings.rate_limit_per_minute} requests per "
                          "minute exceeded", headers={"Retry-After": str(int(wait))})
    return caller
