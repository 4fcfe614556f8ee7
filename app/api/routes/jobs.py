"""``/v1/jobs``: a job's state (with ETag), its attempts, its plan (JSON, PDDL or a behaviour
tree), its events (SSE, see event_streams), cancel, listing."""

from __future__ import annotations

import asyncio
from typing import Annotated, Any

from fastapi import APIRouter, Header, Query, Request, Response
from fastapi.responses import JSONResponse, StreamingResponse

from app.api.auth import Caller
from app.api.deps import CallerDep, ResourcesDep, SessionDep
from app.api.errors import PROBLEMS, APIError, Conflict, NotFound, TooManyStreams
from app.api.event_streams import CAP_RETRY_AFTER_S, EventStreamResponse, StreamRefusal
from app.api.negotiation import media_types, negotiate
from app.api.schemas import (
    STRUCTURED_PLAN_SCHEMA,
    AttemptList,
    JobOut,
    JobPage,
    ProgressOut,
    ProgressRequest,
    ProposalAccept,
)
from app.api.state import api_state
from app.api.views import attempt_out, etag, job_headers, job_out
from app.db import repo
from app.db.cursor import InvalidCursorError
from app.db.enums import JobStatus
from app.db.models import Job
from app.pipeline.job_plan import job_structured_plan
from app.pipeline.progress import ProgressReport, StepStatus, report_progress
from app.planning.export import PlanFormat, export

router = APIRouter(prefix="/v1/jobs", tags=["jobs"], responses=PROBLEMS)

PLAN_REVISION_HEADER = "X-Duplex-Plan-Revision"
"""Names the revision of the plan served (the job's ``plan_revision``)."""


async def _job_or_404(session: SessionDep, job_id: str, tenant: str) -> Job:
    job = await repo.get_job(session, job_id=job_id, tenant=tenant)
    if job is None:
        raise NotFound(f"no job '{job_id}'")
    return job


@router.get("", response_model=JobPage)
async def list_jobs(
    session: SessionDep, caller: CallerDep,
    status: Annotated[JobStatus | None, Query()] = None,
    domain: Annotated[str | None, Query(max_length=64)] = None,
    limit: Annotated[int, Query(ge=1, le=200)] = 50,
    cursor: Annotated[str | None, Query(max_length=500)] = None,
) -> JobPage:
    try:
        page = await repo.list_jobs(session, tenant=caller.tenant, status=status,
                                    domain_id=domain, limit=limit, cursor=cursor)
    except InvalidCursorError as exc:
        raise APIError(f"invalid cursor: {exc}") from exc
    return JobPage(items=[job_out(j) for j in page.jobs], next_cursor=page.next_cursor)


def _matches(if_none_match: str, tag: str) -> bool:
    """RFC 9110 If-None-Match: weak comparison, so ``"x"`` matches ``W/"x"``; ``*`` matches."""
    opaque = tag.removeprefix("W/")
    return any(t.strip() == "*" or t.strip().removeprefix("W/") == opaque
               for t in if_none_match.split(","))


@router.get("/{job_id}", response_model=JobOut,
            responses={304: {"description": "unchanged since the ETag in If-None-Match"}})
async def get_job(job_id: str, session: SessionDep, caller: CallerDep, response: Response,
                  if_none_match: Annotated[str | None, Header()] = None) -> JobOut | Response:
    job = await _job_or_404(session, job_id, caller.tenant)
    tag = etag(job)
    if if_none_match and _matches(if_none_match, tag):
        return Response(status_code=304, headers={"ETag": tag})
    count = await repo.count_attempts(session, job_id=job.id)
    response.headers["ETag"] = tag
    return job_out(job, attempts=count)


@router.get("/{job_id}/attempts", response_model=AttemptList)
async def get_attempts(job_id: str, session: SessionDep, caller: CallerDep) -> AttemptList:
    job = await _job_or_404(session, job_id, caller.tenant)
    attempts = await repo.list_attempts(session, job.id)
    return AttemptList(job_id=job.id, items=[attempt_out(a) for a in attempts])


def _plan_content() -> dict[str, Any]:
    """The plan's media types for the OpenAPI document: the structured plan's schema for JSON."""
    content: dict[str, Any] = {"application/json": {"schema": STRUCTURED_PLAN_SCHEMA}}
    for fmt in (PlanFormat.PDDL, PlanFormat.BT):
        for media in media_types(fmt):
            content[media] = {"schema": {"type": "string"}}
    return content


@router.get("/{job_id}/plan", response_class=Response,
            responses={200: {"content": _plan_content(),
                             "description": "the job's best plan: ``json`` (the structured "
                             "plan), ``pddl`` (an IPC plan file) or ``bt`` (BehaviorTree.CPP v4 "
                             "XML); the X-Duplex-Plan-Revision header names its revision"},
                       409: {"description": "the job has not succeeded (its ``status`` is in "
                             "problem's ``job_status``), or its plan no longer runs on its domain"}})
async def get_plan(
    job_id: str, session: SessionDep, caller: CallerDep, resources: ResourcesDep,
    named: Annotated[PlanFormat | None, Query(
        alias="format", description="json, pddl or bt; wins over Accept (application/json, text/plain or "
        "application/x-pddl-plan, application/xml)")] = None,
    checks: Annotated[bool, Query(description="bt: check each step's preconditions "
                                  "(Condition nodes) before its action")] = False,
    accept: Annotated[str | None, Header(include_in_schema=False)] = None,
) -> Response:
    fmt, content_type = negotiate(named, accept)
    job = await _job_or_404(session, job_id, caller.tenant)
    plan = await job_structured_plan(session, resources.library, job)
    await session.close()
    body = await asyncio.to_thread(export, plan, fmt, checks=checks)
    # The plan's revision: a background improvement may replace it (issue 29).
    headers = {"Vary": "Accept", PLAN_REVISION_HEADER: str(job.plan_revision)}
    if isinstance(body, str):
        return Response(body, media_type=content_type, headers=headers)
    return JSONResponse(body, media_type=content_type, headers=headers)


@router.post("/{job_id}/progress", response_model=ProgressOut,
             responses={404: {"description": "no such job of this tenant"},
                        409: {"description": "the job has no plan to execute (not succeeded, "
                              "cancelled), or it changed while the report was taken"},
                        422: {"description": "the step is not in the plan, or the observation "
                              "is text or does not fit the domain"},
                        503: {"description": "no planner slot came free for the replan"}})
async def post_progress(job_id: str, body: ProgressRequest, caller: CallerDep,
                        resources: ResourcesDep, response: Response) -> ProgressOut:
    """Report a step of the job's plan as done or failed, with the observed state: a failed
    step or a state other than the plan expects replans from the observed state."""
    report = ProgressReport(body.step, StepStatus(body.status), body.observation)
    outcome = await report_progress(resources.use_cases, job_id=job_id,
                                    tenant=caller.tenant, report=report)
    if outcome is None:
        raise NotFound(f"no job '{job_id}'")
    response.headers["ETag"] = etag(outcome.job)
    difference = outcome.difference
    return ProgressOut(job=job_out(outcome.job, attempts=outcome.attempts),
                       replanned=outcome.replanned, repeated=outcome.repeated,
                       attempt=outcome.attempt_seq,
                       missing=list(difference.missing) if difference else [],
                       unexpected=list(difference.unexpected) if difference else [])


@router.post("/{job_id}/proposal", response_model=JobOut,
             responses={404: {"description": "no such job of this tenant"},
                        409: {"description": "the job has no proposed plan, or its plan is no "
                              "longer the revision named (read the job again)"}})
async def accept_proposal(job_id: str, body: ProposalAccept, session: SessionDep,
                          caller: CallerDep, response: Response) -> JobOut:
    """Accept the job's proposed plan: it becomes the job's plan (a new plan_revision), and the
    progress record is cleared, since execution restarts at the new plan's first step."""
    job = await _job_or_404(session, job_id, caller.tenant)
    proposal = job.proposed_plan
    if proposal is None or job.plan_revision != body.revision:
        raise Conflict(f"job '{job.id}' has no proposed plan for plan revision {body.revision} "
                       f"(its plan is revision {job.plan_revision})",
                       extra={"job_status": str(job.status)})
    accepted = await repo.accept_proposal(session, job_id=job.id, version=job.version,
                                          proposal=proposal)
    await session.commit()
    fresh = await _job_or_404(session, job_id, caller.tenant)
    if not accepted:
        raise Conflict(f"job '{job.id}' changed while the proposal was accepted: read it and "
                       "try again", extra={"job_status": str(fresh.status)})
    response.headers["ETag"] = etag(fresh)
    return job_out(fresh, attempts=await repo.count_attempts(session, job_id=job.id))


@router.delete("/{job_id}", response_model=JobOut,
               responses={202: {"model": JobOut, "description": "cancel requested: the job "
                                "ends at its next step"}})
async def cancel_job(job_id: str, session: SessionDep, caller: CallerDep,
                     resources: ResourcesDep, response: Response) -> JobOut:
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
    job_headers(response, job)
    return job_out(job)


def _stream_key(caller: Caller, request: Request) -> str:
    """Whose streams a stream counts against: the API key, else (no key) the client address."""
    if caller.key_id is not None:
        return f"key:{caller.key_id}"
    return f"anon:{request.client.host if request.client else ''}"


@router.get("/{job_id}/events", response_class=StreamingResponse,
            responses={200: {"content": {"text/event-stream": {}},
                             "description": "attempt, status and end events (SSE)"}})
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
