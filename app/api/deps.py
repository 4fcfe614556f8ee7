"""The routers' dependencies, as ``Annotated`` aliases: resources, a DB session, the caller
(``app.api.auth`` says who it is), admin rights, who may read ``/metrics``, the
``Idempotency-Key`` header."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Annotated

from fastapi import Depends, Header, Request
from sqlalchemy.ext.asyncio import AsyncSession

from app.api.auth import Caller, identify
from app.api.errors import Forbidden
from app.api.state import api_state
from app.resources import Resources


async def get_resources(request: Request) -> Resources:
    # async: FastAPI runs a plain ``def`` dependency in its thread pool, a thread hop per request.
    resources: Resources = request.app.state.resources
    return resources


ResourcesDep = Annotated[Resources, Depends(get_resources)]


async def get_session(resources: ResourcesDep) -> AsyncIterator[AsyncSession]:
    async with resources.sessions() as session:
        yield session


SessionDep = Annotated[AsyncSession, Depends(get_session)]


async def get_caller(request: Request, resources: ResourcesDep) -> Caller:
    state = api_state(request)
    return await identify(request, resources, state.keys, state.limiter)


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


IdempotencyKey = Annotated[str | None, Header(max_length=255)]
