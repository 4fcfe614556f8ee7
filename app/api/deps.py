"""Dependencies shared by the routers: resources, a DB session, the caller's identity."""

from __future__ import annotations

from collections.abc import AsyncIterator
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.ext.asyncio import AsyncSession

from app.api.errors import Forbidden, RateLimited, Unauthorized
from app.api.keycache import CachedKey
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


@dataclass(frozen=True)
class Caller:
    tenant: str
    is_admin: bool
    key_id: str | None


async def get_caller(request: Request, resources: ResourcesDep) -> Caller:
    """Identify the caller by its Bearer key. With no keys defined at all the server runs open,
    which ``duplex serve`` only allows on loopback. The database is asked only when the key
    cache does not know the answer, in a session of its own: most requests then need none."""
    header = request.headers.get("authorization", "")
    cache = resources.keys
    if header:
        scheme, _, secret = header.partition(" ")
        secret = secret.strip()
        if scheme.lower() != "bearer" or not secret:
            raise Unauthorized("use 'Authorization: Bearer <api key>'",
                               headers={"WWW-Authenticate": "Bearer"})
        known, cached = cache.get_key(secret)
        if not known:
            async with resources.sessions() as session:
                row = await repo.find_api_key(session, secret)
            cached = None if row is None else CachedKey(row.id, row.tenant, row.is_admin)
            cache.put_key(secret, cached)
        if cached is None:
            raise Unauthorized("unknown or revoked API key", headers={"WWW-Authenticate": "Bearer"})
        caller = Caller(tenant=cached.tenant, is_admin=cached.is_admin, key_id=cached.key_id)
    else:
        any_keys = cache.any_keys()
        if any_keys is None:
            async with resources.sessions() as session:
                any_keys = await repo.has_active_api_keys(session)
            cache.put_any_keys(any_keys)
        if any_keys:
            raise Unauthorized("an API key is required", headers={"WWW-Authenticate": "Bearer"})
        caller = Caller(tenant=ANONYMOUS_TENANT, is_admin=True, key_id=None)
    wait = resources.limiter.take(caller.key_id or f"anon:{request.client.host if request.client else ''}")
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
