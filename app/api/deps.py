"""Dependencies shared by the routers: resources, a DB session, the caller's identity.

Who may call is decided by configuration (``DUPLEX_AUTH``, resolved once at start-up by
``resolve_auth_mode``), never by what the key table holds; ``none`` is also checked per request.
"""

from __future__ import annotations

import ipaddress
from collections.abc import AsyncIterator
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.ext.asyncio import AsyncSession

from app.api.errors import Forbidden, RateLimited, Unauthorized
from app.api.keycache import CachedKey, KeyCache
from app.api.state import api_state
from app.config import AuthMode
from app.db import repo
from app.resources import Resources

ANONYMOUS_TENANT = "default"


async def get_resources(request: Request) -> Resources:
    # async: FastAPI runs a plain ``def`` dependency in its thread pool, a thread hop per request.
    resources: Resources = request.app.state.resources
    return resources


ResourcesDep = Annotated[Resources, Depends(get_resources)]


async def get_session(resources: ResourcesDep) -> AsyncIterator[AsyncSession]:
    async with resources.sessions() as session:
        yield session


SessionDep = Annotated[AsyncSession, Depends(get_session)]


RELAY_HEADERS = ("forwarded", "x-forwarded-for", "x-real-ip")
"""Headers a reverse proxy adds: a request carrying one came from elsewhere, whatever its peer."""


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


def _unauthorized(detail: str) -> Unauthorized:
    return Unauthorized(detail, headers={"WWW-Authenticate": "Bearer"})


def _require_local_peer(request: Request) -> None:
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


async def get_caller(request: Request, resources: ResourcesDep) -> Caller:
    """Identify the caller under the mode fixed at start-up (``app.state.auth_mode``).

    ``keys``: a valid Bearer key, else 401. ``none``: only a loopback peer no proxy relayed
    (else 403), the admin of tenant ``default``; a key it sends is checked and acts for its
    own tenant. The database is asked only when the key cache does not know the answer, in a
    session of its own: most requests then need none."""
    mode: AuthMode = request.app.state.auth_mode
    if mode is AuthMode.NONE:
        _require_local_peer(request)
    header = request.headers.get("authorization", "")
    if header:
        caller = await _key_caller(header, resources, api_state(request).keys)
    elif mode is AuthMode.NONE:
        caller = Caller(tenant=ANONYMOUS_TENANT, is_admin=True, key_id=None)
    else:
        raise _unauthorized("an API key is required: send 'Authorization: Bearer <api key>'")
    limiter = api_state(request).limiter
    wait = limiter.take(caller.key_id or f"anon:{request.client.host if request.client else ''}")
    if wait is not None:
        raise RateLimited(f"rate limit of {resources.settings.rate_limit_per_minute} requests per "
                          "minute exceeded", headers={"Retry-After": str(int(wait))})
    return caller


CallerDep = Annotated[Caller, Depends(get_caller)]


async def require_admin(caller: CallerDep) -> Caller:
    if not caller.is_admin:
        raise Forbidden("this operation needs an admin API key")
    return caller


AdminDep = Annotated[Caller, Depends(require_admin)]


async def require_metrics_reader(request: Request, resources: ResourcesDep) -> None:
    """Let the caller read ``/metrics``: anyone with ``DUPLEX_METRICS_PUBLIC``, else whoever may
    call the API (any valid key in ``keys`` mode: a scraper needs no admin rights)."""
    if not resources.settings.metrics_public:
        await get_caller(request, resources)
