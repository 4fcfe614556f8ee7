"""``POST /v1/plans``: the fast system inside the request; failures go to the slow system,
or, when no repair can run for them, end the job at once."""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import Awaitable
from typing import Annotated, Any

from fastapi import APIRouter, Header, Request
from fastapi.responses import JSONResponse

from app.api.deps import Caller, CallerDep, ResourcesDep
from app.api.disconnect import cancel_on_disconnect
from app.api.errors import APIError, PayloadTooLarge, PlannerBusy
from app.api.schemas import PlanRequest
from app.api.views import etag, job_view
from app.db import repo
from app.db.enums import JobStatus
from app.db.errors import IdempotencyKeyTakenError
from app.db.models import Job, new_id
from app.logging_setup import job_id_var
from app.pipeline.domains import resolve_domain
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import NoPlannerSlotError, run_fast
from app.pipeline.policy import FailedAttempt, NoRepair, next_repair
from app.pipeline.records import Attempt, FailureReason
from app.pipeline.store import settle_fast
from app.planning import DomainSpec, SolverLimits, UnknownDomainError
from app.resources import Resources

router = APIRouter(prefix="/v1", tags=["plans"])

POLL_S = 0.2


def _respond(job: Job, attempts: int, *, extra: dict[str, Any] | None = None) -> JSONResponse:
    final = JobStatus(job.status).is_final
    body = job_view(job, attempts=attempts) | (extra or {})
    headers = {"ETag": etag(job), "Location": f"/v1/jobs/{job.id}"}
    return JSONResponse(body, status_code=200 if final else 202, headers=headers)


class IdempotencyKeyReused(APIError):
    """The key names an earlier request with another body (the Idempotency-Key draft's 422):
    answering with that request's job would hand the client a plan for a task it did not send."""

    status, code, title = 422, "idempotency_key_reused", "Idempotency key reused"


async def _reply_existing(resources: Resources, tenant: str, key: str, *, domain_id: str,
                          body: PlanRequest) -> JSONResponse | None:
    async with resources.sessions() as session:
        job = await repo.find_job_by_idempotency_key(session, tenant=tenant,
                                                     idempotency_key=key)
        if job is None:
            return None
        if (job.domain_id, job.task, job.observation) != (domain_id, body.task,
                                                          body.observation):
            raise IdempotencyKeyReused(
                f"Idempotency-Key '{key}' was first sent with another domain, task or "
                f"observation (job {job.id}); use a new key for a new request")
        return _respond(job, await repo.count_attempts(session, job_id=job.id),
                        extra={"idempotent_replay": True})


async def _wait_final(resources: Resources, job_id: str, tenant: str, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        async with resources.sessions() as session:
            job = await repo.get_job(session, job_id=job_id, tenant=tenant)
        if job is None or JobStatus(job.status).is_final:
            return
        await asyncio.sleep(POLL_S)


async def _create_job(resources: Resources, caller: Caller, spec: DomainSpec, body: PlanRequest,
                      job_id: str, idempotency_key: str | None) -> None:
    options = body.options
    # One INSERT: on PostgreSQL it goes without BEGIN and COMMIT around it.
    await resources.transactions.run_one_statement(
        repo.create_job.sync, tenant=caller.tenant, domain_id=spec.id, task=body.task,
        observation=body.observation, options=options.model_dump(mode="json"),
        idempotency_key=idempotency_key,
        webhook_url=str(options.webhook_url) if options.webhook_url else None,
        # The fast path holds the job like a worker would: if this process dies mid-request
        # the lease runs out and the sweeper hands it to the slow system; never sooner.
        lease_owner=resources.fast_owner,
        lease_s=resources.settings.fast_lease_s(
            resources.settings.fast_planner_limit_s(options.time_limit)),
        job_id=job_id,
    )


async def _first_wait(waiting: asyncio.Event, fast: asyncio.Future[Any]) -> None:
    """Return once the fast path waits on something slow (``waiting``) or has ended."""
    waiter = asyncio.ensure_future(waiting.wait())
    try:
        await asyncio.wait((waiter, fast), return_when=asyncio.FIRST_COMPLETED)
    finally:
        waiter.cancel()


async def _timed(work: Awaitable[Attempt]) -> tuple[Attempt, float]:
    started = time.perf_counter()
    attempt = await work
    return attempt, time.perf_counter() - started


def _observe(resources: Resources, attempt: Attempt, elapsed: float) -> None:
    metrics = resources.metrics
    metrics.observe("duplex_fast_path_seconds", "Fast path wall time", elapsed)
    metrics.inc("duplex_fast_outcomes_total", "Fast path outcomes",
                outcome="succeeded" if attempt.succeeded else str(attempt.failure_reason))
    for call in attempt.llm_calls:
        metrics.inc("duplex_llm_tokens_total", "LLM tokens", float(call.prompt_tokens or 0),
                    kind="prompt", system="fast")
        metrics.inc("duplex_llm_tokens_total", "LLM tokens", float(call.completion_tokens or 0),
                    kind="completion", system="fast")
    if attempt.solve is not None:
        metrics.observe("duplex_planner_seconds", "Planner wall time",
                        attempt.solve.planner_time_s, endpoint="plans")


async def _no_repair(resources: Resources, spec: DomainSpec, attempt: Attempt
                     ) -> NoRepair | None:
    """Why no repair can run after the failed fast attempt (its job then ends now, answered
    200), or None; the slow system decides with the same function, so it agrees."""
    if attempt.succeeded or attempt.failure_reason is FailureReason.CANCELLED:
        return None
    slow = resources.slow
    # In a thread: re-checking a large extraction takes a tenth of a second.
    decision = await asyncio.to_thread(
        next_repair, spec.model, FailedAttempt.of(attempt), done=frozenset(),
        slow_model=slow.slow_llm is not None, rounds_left=slow.max_rounds)
    return decision if isinstance(decision, NoRepair) else None


def _check_sizes(body: PlanRequest, max_text: int, max_structured: int) -> None:
    """Refuse (413) a task text and text observation longer than ``max_text`` together, or a
    structured observation longer than ``max_structured`` as compact JSON: reading them costs
    time in proportion, and they are stored with the job."""
    observation = body.observation
    text = len(body.task) + (len(observation) if isinstance(observation, str) else 0)
    if text > max_text:
        what = ("the task text is" if not isinstance(observation, str) else
                "the task text and the observation text are together")
        raise PayloadTooLarge(f"{what} {text} characters; the limit is {max_text}")
    if isinstance(observation, dict):
        size = len(json.dumps(observation, ensure_ascii=False, separators=(",", ":")))
        if size > max_structured:
            raise PayloadTooLarge(f"the observation is {size} characters as JSON; the limit is "
                                  f"{max_structured}")


def _no_slot(fast: asyncio.Future[Any]) -> NoPlannerSlotError | None:
    """The fast path's ``NoPlannerSlotError``, if it ended with one."""
    if not fast.done() or fast.cancelled():
        return None
    error = fast.exception()
    return error if isinstance(error, NoPlannerSlotError) else None


@router.post("/plans", status_code=200, responses={202: {"description": "queued for the slow "
                                                              "system"}})
async def create_plan(
    body: PlanRequest, request: Request, resources: ResourcesDep, caller: CallerDep,
    idempotency_key: Annotated[str | None, Header(max_length=255)] = None,
) -> JSONResponse:
    settings = resources.settings
    _check_sizes(body, settings.max_task_chars, settings.max_observation_chars)
    spec = await resolve_domain(resources.sessions, resources.library,
                                domain_id=body.domain, tenant=caller.tenant)
    if spec is None:
        raise UnknownDomainError(f"unknown domain '{body.domain}'")
    if idempotency_key:
        replay = await _reply_existing(resources, caller.tenant, idempotency_key,
                                       domain_id=spec.id, body=body)
        if replay is not None:
            return replay
    options = body.options
    job_id = new_id()
    job_id_var.set(job_id)
    limit = min(options.time_limit or settings.fast_planner_time_limit_s,
                settings.max_request_planner_time_limit_s)
    budget = PlannerBudget(limits=SolverLimits(time_limit_s=limit,
                                               memory_limit_mb=settings.planner_memory_limit_mb))
    async with cancel_on_disconnect(request) as cancel:
        waiting = asyncio.Event()
        fast = asyncio.ensure_future(_timed(run_fast(resources.fast, spec, body.task,
                                                     body.observation, budget=budget,
                                                     cancel=cancel, on_waiting=waiting.set,
                                                     bounded_wait=True)))
        try:
            # The job's INSERT runs while the fast path waits for its LLM call (or planner),
            # which takes far longer: storing the job costs the request no time. It starts
            # once the LLM request is sent: its work would otherwise hold up the sending, and
            # the LLM's time counts from its arrival. The row is committed before anything of
            # the attempt is stored.
            await _first_wait(waiting, fast)
            busy = _no_slot(fast)
            if busy is not None:
                # Every planner slot stayed busy before anything was stored: nothing to keep.
                resources.metrics.inc("duplex_planner_busy_total",
                                      "Requests refused because no planner slot came free",
                                      endpoint="plans")
                raise PlannerBusy.after(limit) from busy
            await _create_job(resources, caller, spec, body, job_id, idempotency_key)
        except BaseException as exc:
            # No job, so nothing may run for it: the planner stops at the event, the LLM call
            # with the task.
            cancel.set()
            fast.cancel()
            await asyncio.gather(fast, return_exceptions=True)
            if isinstance(exc, IdempotencyKeyTakenError):
                replay = await _reply_existing(resources, caller.tenant, idempotency_key or "",
                                               domain_id=spec.id, body=body)
                if replay is not None:
                    return replay
            raise
        attempt, elapsed = await fast
    _observe(resources, attempt, elapsed)

    hung_up = attempt.failure_reason is FailureReason.CANCELLED
    job_row = await settle_fast(resources.transactions, job_id=job_id, attempt=attempt,
                                owner=resources.fast_owner,
                                no_repair=await _no_repair(resources, spec, attempt))
    if job_row is not None:
        if options.webhook_url is not None and resources.slow.notify is not None:
            resources.spawn(resources.slow.notify(job_id))
        count = 1  # the fast path finished the job: its one attempt
    else:
        if not (attempt.succeeded or hung_up):
            await resources.queue.enqueue(job_id)
            wait = min(options.wait, settings.max_wait_s)
            if wait > 0:
                await _wait_final(resources, job_id, caller.tenant, wait)
        # The slow system may have added rounds meanwhile, or (a final job the fast path could
        # not finish) settled it otherwise.
        async with resources.sessions() as session:
            job_row = await repo.get_job(session, job_id=job_id, tenant=caller.tenant)
            if job_row is None:
                raise APIError("the job vanished while it was being planned")
            count = await repo.count_attempts(session, job_id=job_id)
    extra: dict[str, Any] = {
        "extractor": attempt.extractor,
        "fast": {
            "succeeded": attempt.succeeded,
            "failure_reason": str(attempt.failure_reason) if attempt.failure_reason else None,
            "failure_message": attempt.failure_message,
            "timings": {k: round(v, 4) for k, v in attempt.timings.items()},
            "diagnostics": [d.to_json() for d in attempt.diagnostics],
        },
    }
    return _respond(job_row, count, extra=extra)
