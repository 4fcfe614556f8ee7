"""``/v1/jobs``: a job's state (with ETag), its attempts, its events (SSE), cancel, listing."""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator
from typing import Annotated, Any

from fastapi import APIRouter, Header, Query, Request
from fastapi.responses import JSONResponse, Response, StreamingResponse

from app.api.deps import CallerDep, ResourcesDep, SessionDep
from app.api.errors import APIError, NotFound
from app.api.views import attempt_view, etag, job_view
from app.db import repo
from app.db.cursor import InvalidCursorError
from app.db.enums import JobStatus
from app.resources import Resources

router = APIRouter(prefix="/v1/jobs", tags=["jobs"])

SSE_POLL_S = 0.5
SSE_HEARTBEAT_S = 15.0
SSE_MAX_S = 3600.0


async def _job_or_404(session: SessionDep, job_id: str, tenant: str) -> Any:
    job = await repo.get_job(session, job_id=job_id, tenant=tenant)
    if job is None:
        raise NotFound(f"no job '{job_id}'")
    return job


@router.get("")
async def list_jobs(
    session: SessionDep, caller: CallerDep,
    status: Annotated[JobStatus | None, Query()] = None,
    domain: Annotated[str | None, Query(max_length=64)] = None,
    limit: Annotated[int, Query(ge=1, le=200)] = 50,
    cursor: Annotated[str | None, Query(max_length=500)] = None,
) -> dict[str, Any]:
    try:
        page = await repo.list_jobs(session, tenant=caller.tenant, status=status,
                                    domain_id=domain, limit=limit, cursor=cursor)
    except InvalidCursorError as exc:
        raise APIError(f"invalid cursor: {exc}") from exc
    return {"items": [job_view(j) for j in page.jobs], "next_cursor": page.next_cursor}


def _matches(if_none_match: str, tag: str) -> bool:
    """RFC 9110 If-None-Match: weak comparison, so ``"x"`` matches ``W/"x"``; ``*`` matches."""
    opaque = tag.removeprefix("W/")
    return any(t.strip() == "*" or t.strip().removeprefix("W/") == opaque
               for t in if_none_match.split(","))


@router.get("/{job_id}")
async def get_job(job_id: str, session: SessionDep, caller: CallerDep,
                  if_none_match: Annotated[str | None, Header()] = None) -> Response:
    job = await _job_or_404(session, job_id, caller.tenant)
    tag = etag(job)
    if if_none_match and _matches(if_none_match, tag):
        return Response(status_code=304, headers={"ETag": tag})
    count = await repo.count_attempts(session, job_id=job.id)
    return JSONResponse(job_view(job, attempts=count), headers={"ETag": tag})


@router.get("/{job_id}/attempts")
async def get_attempts(job_id: str, session: SessionDep, caller: CallerDep) -> dict[str, Any]:
    job = await _job_or_404(session, job_id, caller.tenant)
    attempts = await repo.list_attempts(session, job.id)
    return {"job_id": job.id, "items": [attempt_view(a) for a in attempts]}


@router.delete("/{job_id}")
async def cancel_job(job_id: str, session: SessionDep, caller: CallerDep,
                     resources: ResourcesDep) -> JSONResponse:
    before = await repo.get_job(session, job_id=job_id, tenant=caller.tenant)
    was_final = before is not None and JobStatus(before.status).is_final
    job = await repo.request_cancel(session, job_id=job_id, tenant=caller.tenant)
    await session.commit()
    if job is None:
        raise NotFound(f"no job '{job_id}'")
    final = JobStatus(job.status).is_final
    if final and not was_final and job.webhook_url and resources.slow.notify is not None:
        # A queued job cancelled here never reaches a worker: notify from the API.
        resources.spawn(resources.slow.notify(job.id))
    return JSONResponse(job_view(job), status_code=200 if final else 202,
                        headers={"ETag": etag(job)})


def _sse(event: str, data: dict[str, Any], event_id: str | None = None) -> str:
    head = f"id: {event_id}\n" if event_id else ""
    return f"{head}event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n"


async def _events(resources: Resources, request: Request, job_id: str, tenant: str
                  ) -> AsyncIterator[str]:
    # The database is the source of truth and workers may run elsewhere: poll it for changes.
    version, seen_attempts, idle = -1, 0, 0.0
    loop = asyncio.get_running_loop()
    started = loop.time()
    yield "retry: 2000\n\n"
    while loop.time() - started < SSE_MAX_S:
        if await request.is_disconnected():
            return
        async with resources.sessions() as session:
            job = await repo.get_job(session, job_id=job_id, tenant=tenant)
            if job is None:
                yield _sse("error", {"detail": "job not found"})
                return
            if job.version != version:
                attempts = await repo.list_attempts(session, job_id)
                for attempt in attempts[seen_attempts:]:
                    yield _sse("attempt", attempt_view(attempt), f"{job_id}-a{attempt.seq}")
                seen_attempts = len(attempts)
                version = job.version
                yield _sse("status", job_view(job, attempts=seen_attempts),
                           f"{job_id}-v{job.version}")
                idle = 0.0
                if JobStatus(job.status).is_final:
                    yield _sse("end", {"status": str(job.status)})
                    return
        await asyncio.sleep(SSE_POLL_S)
        idle += SSE_POLL_S
        if idle >= SSE_HEARTBEAT_S:
            idle = 0.0
            yield ": keep-alive\n\n"


@router.get("/{job_id}/events")
async def job_events(job_id: str, request: Request, resources: ResourcesDep,
                     session: SessionDep, caller: CallerDep) -> StreamingResponse:
    await _job_or_404(session, job_id, caller.tenant)
    await session.close()
    return StreamingResponse(_events(resources, request, job_id, caller.tenant),
                             media_type="text/event-stream",
                             headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})
