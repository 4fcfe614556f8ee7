"""``/healthz`` (alive), ``/readyz`` (database, queue, planner): open to probes; ``/metrics``
(Prometheus): needs a key unless ``DUPLEX_METRICS_PUBLIC``."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from fastapi import APIRouter, Depends, Response
from fastapi.responses import PlainTextResponse
from sqlalchemy import func, select, text

from app.api.deps import ResourcesDep, require_metrics_reader
from app.api.errors import PROBLEMS
from app.api.schemas import Health, Readiness
from app.db.models import Job
from app.planning.downward import planner_paths
from app.planning.model import PlannerUnavailableError

router = APIRouter(tags=["health"])


def service_version() -> str:
    try:
        return version("duplex")
    except PackageNotFoundError:
        return "0+unknown"


@router.get("/healthz", response_model=Health)
async def healthz() -> Health:
    return Health(status="ok", version=service_version())


@router.get("/readyz", response_model=Readiness,
            responses={503: {"model": Readiness, "description": "not ready"}})
async def readyz(resources: ResourcesDep, response: Response) -> Readiness:
    checks: dict[str, str] = {}
    try:
        async with resources.engine.connect() as conn:
            await conn.execute(text("SELECT 1"))
        checks["database"] = "ok"
    except Exception as exc:
        checks["database"] = f"error: {type(exc).__name__}"
    checks["queue"] = "ok" if await resources.queue.ping() else "unreachable"
    checks["queue_kind"] = resources.queue.kind
    try:
        planner_paths()
        checks["planner"] = "ok"
    except PlannerUnavailableError as exc:
        checks["planner"] = f"error: {exc}"
    ready = all(checks[k] == "ok" for k in ("database", "queue", "planner"))
    response.status_code = 200 if ready else 503
    return Readiness(status="ready" if ready else "not_ready", checks=checks)


# Job counts are every tenant's: a key is needed unless the operator made them public.
@router.get("/metrics", response_class=PlainTextResponse,
            dependencies=[Depends(require_metrics_reader)], responses=PROBLEMS)
async def metrics(resources: ResourcesDep) -> PlainTextResponse:
    gauges: dict[str, tuple[str, float]] = {}
    depth = await resources.queue.depth()
    if depth is not None:
        gauges["duplex_queue_depth"] = ("Jobs waiting in the queue", float(depth))
    try:
        async with resources.sessions() as session:
            rows = (await session.execute(
                select(Job.status, func.count()).group_by(Job.status))).all()
        for status, count in rows:
            gauges[f"duplex_jobs_{status}"] = (f"Jobs currently {status}", float(count))
    except Exception:
        pass  # metrics must answer even when the database does not
    return PlainTextResponse(resources.metrics.render(gauges),
                             media_type="text/plain; version=0.0.4")
