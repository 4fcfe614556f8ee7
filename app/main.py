"""The FastAPI application factory."""

from __future__ import annotations

import asyncio
import gc
import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI

from app.api.auth import resolve_auth_mode
from app.api.errors import install as install_errors
from app.api.middleware import BodyLimitMiddleware, RequestContextMiddleware
from app.api.routes import ROUTERS
from app.config import Settings
from app.db.migrate import schema_status, upgrade_to_head
from app.db.session import is_sqlite
from app.pipeline.jobs import release_orphans, sweep
from app.planning.domains.library import DomainLibrary
from app.queue import ArqQueue, InProcessQueue
from app.resources import Resources, open_resources, slow_handler

log = logging.getLogger("duplex.api")


class SchemaOutOfDateError(RuntimeError):
    """The database schema is older than the code: run ``duplex migrate``."""


async def _check_schema(settings: Settings) -> None:
    status = await schema_status(settings.database_url)
    if status.up_to_date:
        return
    if is_sqlite(settings.database_url):
        # The embedded default migrates itself; a shared PostgreSQL is migrated on purpose.
        await upgrade_to_head(settings.database_url)
        return
    raise SchemaOutOfDateError(
        f"the database schema is at {status.current or 'nothing'}, the code needs {status.head}:"
        " run 'duplex migrate' first"
    )


async def _sweeper_loop(resources: Resources) -> None:
    while True:
        await asyncio.sleep(resources.settings.sweep_interval_s)
        try:
            await sweep(resources.sessions, resources.queue)
        except Exception:
            log.exception("sweep failed")


def create_app(settings: Settings | None = None, *, library: DomainLibrary | None = None,
               host: str | None = None) -> FastAPI:
    """Build the app for a server bound to ``host`` (None: not known). Raise AuthConfigError
    when ``DUPLEX_AUTH`` cannot serve that address."""
    settings = settings or Settings()
    auth_mode = resolve_auth_mode(settings.auth, host)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        await _check_schema(settings)
        async with open_resources(settings, role="api", library=library) as resources:
            sweeper: asyncio.Task[None] | None = None
            if settings.redis_url:
                try:
                    resources.queue_box.append(await ArqQueue.connect(settings.redis_url))
                except Exception as exc:
                    raise RuntimeError(f"cannot reach Redis at {settings.redis_url}: {exc}") from exc
            else:
                resources.queue_box.append(
                    InProcessQueue(slow_handler(resources), settings.worker_concurrency))
                await release_orphans(resources.sessions)
                await sweep(resources.sessions, resources.queue, queued_grace_s=0)
                sweeper = asyncio.create_task(_sweeper_loop(resources))
            app.state.resources = resources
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
                if sweeper is not None:
                    sweeper.cancel()

    app = FastAPI(
        title="DUPLEX planning service",
        version="0.1.0",
        description="LLM fact extraction + classical planning + independent validation.",
        lifespan=lifespan,
    )
    app.state.auth_mode = auth_mode
    install_errors(app)
    app.add_middleware(BodyLimitMiddleware, max_body_bytes=settings.max_body_bytes)

    # Outermost: every response, the body limit's 413 included, gets a request id and is counted.
    app.add_middleware(RequestContextMiddleware)

    for router in ROUTERS:
        app.include_router(router)
    return app
