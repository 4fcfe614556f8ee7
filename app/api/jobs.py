"""``/v1/jobs``: a job's state (with ETag), its attempts, its events (SSE, see event_streams),
cancel, listing."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Header, Query, Request
from fastapi.responses import JSONResponse, Response, StreamingResponse

from app.api.deps import Caller, CallerDep, ResourcesDep, SessionDep
from app.api.errors import APIError, NotFound, TooManyStreams
from app.api.event_streams import CAP_RETRY_AFTER_S, EventStreamResponse, StreamRefusal
from app.api.state import api_state
from app.api.views import attempt_view, etag, job_view
from app.db import repo
from app.db.cursor import InvalidCursorError
from app.db.enums import JobStatus

router = APIRouter(prefix="/v1/jobs", tags=["jobs"])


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


def _stream_key(caller: Caller, request: Request) -> str:
    """Whose streams a stream counts against: the API key, else (no key) the client address."""
    if caller.key_id is not None:
        return f"key:{caller.key_id}"
    return f"anon:{request.client.host if request.client else ''}"


@router.get("/{job_id}/events")
async def job_events(job_id: str, request: Request, resources: ResourcesDep,
                     session: SessionDep, caller: CallerDep) -> StreamingResponse:
    # Admission first: a refused stream costs no database read.
    admitted = api_state(request).streams.admit(_stream_key(caller, request))
    if isinstance(admitted, StreamRefusal):
        raise TooManyStreams(admitted.detail, headers={"Retry-After": str(CAP_RETRY_AFTER_S)},
                             extra={"scope": admitted.scope, "limit": admitted.limit})
    try:
        await _job_or_404(session, job_id, caller.tenant)
    except BaseException:
        admitted.release()
        raise
    await session.close()
    return EventStreamResponse(api_state(request).streams.events(caller.tenant, job_id), admitted)
