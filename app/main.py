"""The FastAPI application factory."""

from __future__ import annotations

import logging
import time
import uuid
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager

from fastapi import FastAPI, Request, Response

from app.api import dashboard, domains, health, jobs, plans, solve
from app.api.errors import install as install_errors
from app.api.limits import BodyLimitMiddleware
from app.config import Settings
from app.db.migrate import schema_status, upgrade_to_head
from app.db.session import is_sqlite
from app.logging_setup import request_id_var
from app.pipeline.jobs import release_orphans, sweep
from app.planning.domain_library import DomainLibrary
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
    import asyncio

    while True:
        await asyncio.sleep(resources.settings.sweep_interval_s)
        try:
            await sweep(resources.sessions, resources.queue)
        except Exception:
            log.exception("sweep failed")


def create_app(settings: Settings | None = None, *,
               library: DomainLibrary | None = None) -> FastAPI:
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        import asyncio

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
            try:
                yield
            finally:
                if sweeper is not None:
                    sweeper.cancel()

    app = FastAPI(
        title="DUPLEX planning service",
        version="0.1.0",
        description="LLM fact extraction + classical planning + independent validation.",
        lifespan=lifespan,
    )
    install_errors(app)
    # Added first, so it runs inside request_context: a 413 gets a request id and is counted.
    app.add_middleware(BodyLimitMiddleware, max_body_bytes=settings.max_body_bytes)

    @app.middleware("http")
    async def request_context(request: Request,
                              call_next: Callable[[Request], Awaitable[Response]]) -> Response:
        request_id = request.headers.get("x-request-id") or uuid.uuid4().hex
        request_id_var.set(request_id[:64])
        started = time.perf_counter()
        response = await call_next(request)
        elapsed = time.perf_counter() - started
        response.headers["X-Request-ID"] = request_id
        resources: Resources | None = getattr(request.app.state, "resources", None)
        route = request.scope.get("route")
        path = getattr(route, "path", "unmatched")
        if resources is not None:
            resources.metrics.inc("duplex_http_requests_total", "HTTP requests",
                                  method=request.method, path=path,
                                  status=str(response.status_code))
            resources.metrics.observe("duplex_http_request_seconds", "HTTP latency", elapsed,
                                      method=request.method, path=path)
        log.info("request", extra={"request_id": request_id, "method": request.method,
                                   "path": request.url.path, "status": response.status_code,
                                   "duration_ms": round(elapsed * 1000, 2)})
        return response

    for module in (plans, jobs, solve, domains, health, dashboard):
        app.include_router(module.router)
    return app
