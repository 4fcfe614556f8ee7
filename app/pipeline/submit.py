"""``submit_plan``: the ``POST /v1/plans`` use case. The fast system runs inside the request;
a failure goes to the slow system or, when no repair can run for it, ends the job at once.

The request's size is checked first, then its domain; a request with an Idempotency-Key that
an earlier request already used is answered with that request's job (``Submitted.fast`` None)
when its whole body is the same, and refused otherwise, checked in one place (``_replay``),
whether the earlier job was found before the fast path or won the INSERT while it ran."""

# Kept whole past 300 lines: one use case, read top to bottom in the order a request runs it.

from __future__ import annotations

import asyncio
import json
import threading
import time
from collections.abc import Awaitable, Callable
from contextlib import AbstractAsyncContextManager
from dataclasses import dataclass
from typing import Any

from app.db import repo
from app.db.enums import JobStatus
from app.db.errors import IdempotencyKeyTakenError
from app.db.models import Job, new_id
from app.logging_setup import job_id_var
from app.outcomes import FailureReason
from app.pipeline.context import UseCaseContext
from app.pipeline.domains import ResolvedDomain, resolve_domain_version
from app.pipeline.errors import GoneError, IdempotencyKeyReusedError, TooLargeError
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import first_of, run_fast
from app.pipeline.policy import FailedAttempt, NoRepair, next_repair
from app.pipeline.records import Attempt
from app.pipeline.slots import BusyCount, NoPlannerSlotError
from app.pipeline.store import settle_fast
from app.planning import DomainSpec, UnknownDomainError

POLL_S = 0.2
"""How often a request that waits for the slow system reads its job."""


@dataclass(frozen=True)
class PlanSubmission:
    """One ``POST /v1/plans`` request, as parsed at the edge."""

    tenant: str
    domain: str
    task: str
    observation: str | dict[str, Any] | None
    options: dict[str, Any]
    """The request's options as JSON, stored with the job."""
    wait_s: float
    time_limit_s: float | None
    webhook_url: str | None
    idempotency_key: str | None


@dataclass(frozen=True)
class Submitted:
    """The job a submission ended with, and how many attempts it has."""

    job: Job
    attempts: int
    fast: Attempt | None
    """This request's fast attempt; None when an earlier request's job answers it (a replay)."""


CancelScope = Callable[[], AbstractAsyncContextManager[threading.Event]]
"""Opens a scope whose event is set when the client hangs up (the planner stops at it)."""


def _check_sizes(submission: PlanSubmission, max_text: int, max_structured: int) -> None:
    """Refuse a task text and text observation longer than ``max_text`` together, or a
    structured observation longer than ``max_structured`` as compact JSON: reading them costs
    time in proportion, and they are stored with the job."""
    observation = submission.observation
    text = len(submission.task) + (len(observation) if isinstance(observation, str) else 0)
    if text > max_text:
        what = ("the task text is" if not isinstance(observation, str) else
                "the task text and the observation text are together")
        raise TooLargeError(f"{what} {text} characters; the limit is {max_text}")
    if isinstance(observation, dict):
        size = len(json.dumps(observation, ensure_ascii=False, separators=(",", ":")))
        if size > max_structured:
            raise TooLargeError(f"the observation is {size} characters as JSON; the limit "
                                f"is {max_structured}")


async def _job_of_key(ctx: UseCaseContext, submission: PlanSubmission, key: str
                      ) -> tuple[Job, int] | None:
    """The job an earlier request with this Idempotency-Key made, with its attempt count."""
    async with ctx.sessions() as session:
        job = await repo.find_job_by_idempotency_key(session, tenant=submission.tenant,
                                                     idempotency_key=key)
        if job is None:
            return None
        return job, await repo.count_attempts(session, job_id=job.id)


def _request_parts(domain: str, task: str, observation: str | dict[str, Any] | None,
                   options: dict[str, Any]) -> dict[str, str]:
    """The whole request as the job stores it, each part as canonical JSON: key order and
    spacing do not count, a JSON ``true`` is not ``1``, and an option left out (null) is the
    same as one given its default, as the edge filled it in."""
    parts: dict[str, Any] = {"domain": domain, "task": task, "observation": observation}
    parts.update((f"options.{name}", value) for name, value in options.items()
                 if value is not None)
    return {name: json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
            for name, value in parts.items()}


def _replay(earlier: tuple[Job, int], spec: DomainSpec, submission: PlanSubmission,
            key: str) -> Submitted:
    """Answer with the earlier request's job, if it was sent with the same body: every part,
    options included (another webhook, wait or time limit is another request)."""
    job, attempts = earlier
    first = _request_parts(job.domain_id, job.task, job.observation, job.options or {})
    now = _request_parts(spec.id, submission.task, submission.observation, submission.options)
    differ = sorted(name for name in first.keys() | now.keys() if first.get(name) != now.get(name))
    if differ:
        raise IdempotencyKeyReusedError(
            f"Idempotency-Key '{key}' was first sent with another request body (job {job.id}; "
            f"it differs in {', '.join(differ)}); use a new key for a new request")
    return Submitted(job, attempts, fast=None)


async def _wait_final(ctx: UseCaseContext, job_id: str, tenant: str, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        async with ctx.sessions() as session:
            job = await repo.get_job(session, job_id=job_id, tenant=tenant)
        if job is None or JobStatus(job.status).is_final:
            return
        await asyncio.sleep(POLL_S)


async def _create_job(ctx: UseCaseContext, domain: ResolvedDomain, submission: PlanSubmission,
                      job_id: str) -> None:
    # One INSERT: on PostgreSQL it goes without BEGIN and COMMIT around it.
    await ctx.transactions.run_one_statement(
        repo.create_job.sync, tenant=submission.tenant, domain_id=domain.spec.id,
        domain_version=domain.version, domain_version_id=domain.version_id, task=submission.task,
        observation=submission.observation, options=submission.options,
        idempotency_key=submission.idempotency_key, webhook_url=submission.webhook_url,
        # The fast path holds the job like a worker would: if this process dies mid-request
        # the lease runs out and the sweeper hands it to the slow system; never sooner.
        lease_owner=ctx.fast_owner,
        lease_s=ctx.settings.fast_lease_s(
            ctx.settings.fast_planner_limit_s(submission.time_limit_s)),
        job_id=job_id,
    )


async def _timed(work: Awaitable[Attempt]) -> tuple[Attempt, float]:
    started = time.perf_counter()
    attempt = await work
    return attempt, time.perf_counter() - started


def _observe(ctx: UseCaseContext, attempt: Attempt, elapsed: float) -> None:
    metrics = ctx.metrics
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


async def _no_repair(ctx: UseCaseContext, spec: DomainSpec, attempt: Attempt
                     ) -> NoRepair | None:
    """Why no repair can run after the failed fast attempt (its job then ends now, answered
    200), or None; the slow system decides with the same function, so it agrees."""
    if attempt.succeeded or attempt.failure_reason is FailureReason.CANCELLED:
        return None
    slow = ctx.slow
    # In a thread: re-checking a large extraction takes a tenth of a second.
    decision = await asyncio.to_thread(
        next_repair, spec.model, FailedAttempt.of(attempt), done=frozenset(),
        slow_model=slow.slow_llm is not None, rounds_left=slow.max_rounds)
    return decision if isinstance(decision, NoRepair) else None


def _no_slot(fast: asyncio.Future[Any]) -> NoPlannerSlotError | None:
    """The fast path's ``NoPlannerSlotError``, if it ended with one."""
    if not fast.done() or fast.cancelled():
        return None
    error = fast.exception()
    return error if isinstance(error, NoPlannerSlotError) else None


async def submit_plan(ctx: UseCaseContext, submission: PlanSubmission,
                      cancel_scope: CancelScope) -> Submitted:
    """Plan ``submission``: a new job, its fast attempt in this request, and what follows it
    (the job ends, or goes to the slow system, which the request may wait for), or the job of
    an earlier request with the same Idempotency-Key."""
    settings = ctx.settings
    _check_sizes(submission, settings.max_task_chars, settings.max_observation_chars)
    domain = await resolve_domain_version(ctx.sessions, ctx.library,
                                          domain_id=submission.domain, tenant=submission.tenant)
    if domain is None:
        raise UnknownDomainError(f"unknown domain '{submission.domain}'")
    spec = domain.spec
    key = submission.idempotency_key
    earlier = await _job_of_key(ctx, submission, key) if key else None
    if earlier is None:
        try:
            return await _plan_new(ctx, domain, submission, cancel_scope)
        except IdempotencyKeyTakenError:
            # A request with the same key stored its job while this one's fast path started.
            earlier = await _job_of_key(ctx, submission, key or "")
            if earlier is None:
                raise
    return _replay(earlier, spec, submission, key or "")


async def _plan_new(ctx: UseCaseContext, domain: ResolvedDomain, submission: PlanSubmission,
                    cancel_scope: CancelScope) -> Submitted:
    settings, spec = ctx.settings, domain.spec
    job_id = new_id()
    job_id_var.set(job_id)
    budget = PlannerBudget(limits=settings.fast_limits(submission.time_limit_s))
    async with cancel_scope() as cancel:
        waiting = asyncio.Event()
        fast = asyncio.ensure_future(_timed(run_fast(ctx.fast, spec, submission.task,
                                                     submission.observation, budget=budget,
                                                     cancel=cancel, on_waiting=waiting.set,
                                                     bounded_wait=True,
                                                     refused=BusyCount(ctx.metrics, "plans"))))
        try:
            # The job's INSERT runs while the fast path waits for its LLM call (or planner),
            # which takes far longer: storing the job costs the request no time. It starts
            # once the LLM request is sent: its work would otherwise hold up the sending, and
            # the LLM's time counts from its arrival. The row is committed before anything of
            # the attempt is stored.
            await first_of(waiting, fast)  # the fast path waits on something slow, or ended
            busy = _no_slot(fast)
            if busy is not None:
                # Every planner slot stayed busy before anything was stored: nothing to keep.
                raise busy
            await _create_job(ctx, domain, submission, job_id)
        except BaseException:
            # No job, so nothing may run for it: the planner stops at the event, the LLM call
            # with the task.
            cancel.set()
            fast.cancel()
            await asyncio.gather(fast, return_exceptions=True)
            raise
        attempt, elapsed = await fast
    _observe(ctx, attempt, elapsed)
    return await _follow_up(ctx, spec, submission, job_id, attempt)


async def _follow_up(ctx: UseCaseContext, spec: DomainSpec, submission: PlanSubmission,
                     job_id: str, attempt: Attempt) -> Submitted:
    """Store the fast attempt; end the job with it, or hand the job to the slow system (and
    wait for it as long as the request asked)."""
    settings = ctx.settings
    hung_up = attempt.failure_reason is FailureReason.CANCELLED
    # A succeeded job is stored already improving (the same UPDATE): its answer says so.
    improving = (ctx.improver.initial_state(submission.options, spec)
                 if ctx.improver is not None and attempt.succeeded else None)
    job_row = await settle_fast(ctx.transactions, job_id=job_id, attempt=attempt,
                                owner=ctx.fast_owner,
                                no_repair=await _no_repair(ctx, spec, attempt),
                                improvement=improving)
    if job_row is not None:
        if submission.webhook_url is not None and ctx.slow.notify is not None:
            ctx.spawn(ctx.slow.notify(job_id))
        if ctx.improver is not None and improving is not None \
                and job_row.status == JobStatus.SUCCEEDED:
            ctx.improver.begin(job_id, improving.state)
        return Submitted(job_row, 1, attempt)  # the fast path finished the job: its one attempt
    if not (attempt.succeeded or hung_up):
        await ctx.queue.enqueue(job_id)
        wait = min(submission.wait_s, settings.max_wait_s)
        if wait > 0:
            await _wait_final(ctx, job_id, submission.tenant, wait)
    # The slow system may have added rounds meanwhile, or (a final job the fast path could not
    # finish) settled it otherwise.
    async with ctx.sessions() as session:
        job = await repo.get_job(session, job_id=job_id, tenant=submission.tenant)
        if job is None:
            raise GoneError("the job vanished while it was being planned")
        return Submitted(job, await repo.count_attempts(session, job_id=job_id), attempt)
