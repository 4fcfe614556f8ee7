"""The FastAPI application factory."""

from __future__ import annotations

import gc
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI

from app.api.auth import resolve_auth_mode
from app.api.deadlines import BodyDeadlineMiddleware
from app.api.errors import install as install_errors
from app.api.middleware import BodyLimitMiddleware, HostCheckMiddleware, RequestContextMiddleware
from app.api.routes import ROUTERS
from app.api.state import ApiState
from app.config import AuthMode, Settings
from app.db.migrate import ensure_schema
from app.planning import DomainLibrary
from app.resources import Role, open_resources


def create_app(settings: Settings | None = None, *, library: DomainLibrary | None = None,
               host: str | None = None, schema_ready: bool = False) -> FastAPI:
    """Build the app for a server bound to ``host`` (None: not known). Raise AuthConfigError
    when ``DUPLEX_AUTH`` cannot serve that address. ``schema_ready``: the caller made sure the
    schema is current (``duplex serve`` does, before it says its auth mode); else start-up does."""
    settings = settings or Settings()
    auth_mode = resolve_auth_mode(settings.auth, host)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        if not schema_ready:
            await ensure_schema(settings.database_url, migrations=settings.migrations_dir)
        async with open_resources(settings, Role.API, library=library) as resources:
            app.state.resources = resources
            app.state.api = ApiState.open(resources)
            # What start-up built (modules, the app, the domain library, SQLAlchemy's and
            # pydantic's caches) lives as long as the process. Frozen, it is left out of the
            # collector's full passes, which walked all of it (about 60 ms here) in whichever
            # request happened to trigger one.
            gc.collect()
            gc.freeze()
            try:
                yield
            finally:
                gc.unfreeze()

    app = FastAPI(
        title="DUPLEX planning service",
        version="0.1.0",
        description="LLM fact extraction + classical planning + independent validation.",
        lifespan=lifespan,
    )
    app.state.auth_mode = auth_mode
    install_errors(app)
    app.add_middleware(BodyLimitMiddleware, max_body_bytes=settings.max_body_bytes)
    app.add_middleware(BodyDeadlineMiddleware, timeout_s=settings.request_body_timeout_s)
    if auth_mode is AuthMode.NONE:
        # Before anything reads the request: a rebound page gets nothing, not even /healthz.
        app.add_middleware(HostCheckMiddleware, allowed_hosts=frozenset(settings.allowed_hosts))

    # Outermost: every response, the body limit's 413 included, gets a request id and is counted.
    app.add_middleware(RequestContextMiddleware)

    for router in ROUTERS:
        app.include_router(router)
    return app
