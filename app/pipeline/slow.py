"""The slow system: repair a job that failed the fast path, in rounds, driven by diagnostics.

Each round is stored in its own transaction when it ends, so a worker that dies mid-round leaves
nothing half-written and the next worker redoes only that round. Order of rounds:

1. ``replan``: when the fast path only ran out of planner time, the same problem with the slow
   system's full planner budget (a timeout is not an extraction error).
2. ``deterministic_repair``: no LLM: the Level-1-checked extraction with its unfixable facts
   dropped, when that differs from what was tried.
3. ``llm_repair`` rounds with the slow LLM: diagnostics in words → revised extraction.

The job stops at the first validated plan, when the rounds are used up, when a revision repeats
one already planned (no progress: found before the planner runs, so a repeat costs no planner
time), or when it is cancelled. Which round comes next, and whether one can at all, is
``app.pipeline.policy.next_repair``: the request path asks it too, and when no repair can run
it answers the job as failed at once; a job that reaches this system anyway ends the same way,
with its last attempt's reason and ``repair_skipped`` saying why.
"""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, replace
from typing import Any

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db import repo
from app.db.enums import JobStatus
from app.db.enums import System as DBSystem
from app.db.models import Job
from app.llm.client import LLMClient
from app.pipeline.domains import resolve_domain
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import run_planner_step
from app.pipeline.observation import (
    Observation,
    read_observation,
    task_source,
    with_observation,
)
from app.pipeline.policy import (
    FailedAttempt,
    NoRepair,
    Repair,
    RepairKind,
    next_repair,
    repair_kinds,
)
from app.pipeline.prompts import diagnostics_in_words, repair_messages
from app.pipeline.records import Attempt, FailureReason, System
from app.pipeline.store import store_attempt, store_success
from app.planning import (
    Diagnostic,
    DomainLibrary,
    DomainSpec,
    Extraction,
    PlanningError,
    Severity,
    SolverLimits,
    check_extraction,
    to_problem_pddl,
)
from app.planning.domains import extraction_schema


class TransientJobError(Exception):
    """A fault worth retrying later (LLM 429/5xx/timeout, database gone): the queue retries."""


class _LeaseLostError(Exception):
    """Another worker holds the job now: this one's round must not be stored."""


@dataclass(frozen=True)
class SlowContext:
    sessions: async_sessionmaker[AsyncSession]
    library: DomainLibrary
    slow_llm: LLMClient | None
    planner_slots: asyncio.Semaphore
    max_rounds: int
    planner_limits: SolverLimits
    lease_s: float
    notify: Callable[[str], Awaitable[None]] | None = None
    """Called with the job id after the job reaches a final state (webhooks)."""


@dataclass(frozen=True)
class _State:
    """What the job's stored history says: where to go on from."""

    spec: DomainSpec
    job: Job
    observation: Observation
    last: dict[str, Any] | None
    """The last stored attempt, as stored (extraction, failure reason, diagnostics)."""
    failed: FailedAttempt
    """The last attempt, as the repair policy reads it."""
    last_failure_message: str | None
    last_revision_id: str | None
    slow_rounds: int
    kinds_done: frozenset[RepairKind]
    planned: frozenset[str]
    """The sha256 of every problem the planner already ran on for this job."""


def _repair_schema(spec: DomainSpec) -> dict[str, Any]:
    return {
        "type": "object",
        "properties": {
            "analysis": {"type": "string", "maxLength": 2000},
            "extraction": extraction_schema(spec.model),
        },
        "required": ["analysis", "extraction"],
        "additionalProperties": False,
    }


async def _load_state(ctx: SlowContext, session: AsyncSession, job: Job) -> _State | None:
    spec = await resolve_domain(session, ctx.library, domain_id=job.domain_id, tenant=job.tenant)
    if spec is None:
        return None
    attempts = await repo.list_attempts(session, job.id)
    revisions = await repo.list_revisions(session, job_id=job.id)
    last = attempts[-1] if attempts else None
    # The prompt works from the last attempt that got as far as an extraction; the stop rules
    # look at the very last one.
    basis = next((a for a in reversed(attempts) if a.checked_extraction), last)
    last_info = None
    failed = FailedAttempt(None)
    if last is not None and basis is not None:
        diagnostics = [Diagnostic(d.level, d.code, d.message, Severity(d.severity),
                                  tuple(d.subject or ())) for d in basis.diagnostics]
        last_info = {
            "extraction": basis.checked_extraction,
            "failure_reason": last.failure_reason,
            "diagnostics": diagnostics,
            "problem": next((r.pddl for r in revisions if r.id == basis.revision_id), None),
        }
        failed = FailedAttempt(
            _failure_reason(last.failure_reason), _extraction(basis.checked_extraction),
            basis.extraction, tuple(d for d in diagnostics if d.severity is Severity.ERROR))
    try:
        observation = read_observation(spec, job.observation)
    except PlanningError:
        observation = Observation()
    return _State(
        spec=spec, job=job, observation=observation, last=last_info, failed=failed,
        last_failure_message=last.failure_message if last is not None else None,
        last_revision_id=revisions[-1].id if revisions else None,
        slow_rounds=sum(1 for a in attempts if a.system == DBSystem.SLOW),
        kinds_done=repair_kinds(a.kind for a in attempts),
        # A revision mapped but never planned (a goal that already held, awaiting the slow
        # model's confirmation; a cancelled round) is no repeat of planning work.
        planned=frozenset(r.sha256 for r in revisions if r.id in {
            a.revision_id for a in attempts if a.planner_outcome is not None}),
    )


def _failure_reason(stored: str | None) -> FailureReason | None:
    try:
        return None if stored is None else FailureReason(stored)
    except ValueError:
        return None  # a reason this version does not know: decided like a new failure


def _extraction(stored: Any) -> Extraction | None:
    try:
        return None if not stored else Extraction.from_json(stored)
    except PlanningError:
        return None


def _next_repair(ctx: SlowContext, state: _State) -> Repair | NoRepair:
    """The policy's decision for the job's history: the same one the request made."""
    return next_repair(state.spec.model, state.failed, done=state.kinds_done,
                       slow_model=ctx.slow_llm is not None,
                       rounds_left=ctx.max_rounds - state.slow_rounds)


async def _llm_round(ctx: SlowContext, state: _State, attempt: Attempt) -> tuple[Attempt, Any]:
    assert ctx.slow_llm is not None
    last = state.last or {}
    current = None
    if last.get("extraction"):
        try:
            current = Extraction.from_json(last["extraction"])
        except PlanningError:
            current = None
    messages = repair_messages(
        state.spec, state.job.task, observation_text=state.observation.text,
        extraction=current, problem_pddl=last.get("problem"),
        diagnostics=diagnostics_in_words(last.get("diagnostics", [])),
    )
    record = await ctx.slow_llm.complete_json(messages, schema=_repair_schema(state.spec),
                                              schema_name="repair")
    attempt = replace(attempt, llm_calls=(record,), model=record.model)
    if record.transient and record.parsed is None:
        # Stored like any round (the call is part of the history, and the round count bounds
        # a model that keeps timing out); the caller then defers the next round.
        reason = record.error or "the slow model is unavailable"
        return replace(attempt, failure_reason=FailureReason.SLOW_LLM_ERROR,
                       failure_message=reason,
                       diagnostics=(Diagnostic(2, "repair_llm_unavailable", reason),)), None
    parsed = record.parsed
    if not isinstance(parsed, dict) or not isinstance(parsed.get("extraction"), dict):
        reason = record.error or record.parse_error or (
            "the answer has no 'extraction' object")
        return replace(attempt, failure_reason=FailureReason.SLOW_LLM_ERROR,
                       failure_message=reason,
                       diagnostics=(Diagnostic(2, "repair_unusable", reason),)), None
    return attempt, with_observation(parsed["extraction"], state.observation)


_EXTRACTORS = {RepairKind.REPLAN: "stored", RepairKind.DETERMINISTIC_REPAIR: "repair",
               RepairKind.LLM_REPAIR: "llm"}


async def run_round(ctx: SlowContext, state: _State, kind: RepairKind,
                    cancel: threading.Event) -> Attempt:
    """Run one round of the given kind and return its attempt (not yet stored)."""
    number = state.slow_rounds + 1
    attempt = Attempt(system=System.SLOW, round=number, kind=str(kind),
                      extractor=_EXTRACTORS[kind])
    last = state.last or {}
    budget = PlannerBudget(limits=ctx.planner_limits)
    raw: Any
    if kind in (RepairKind.REPLAN, RepairKind.DETERMINISTIC_REPAIR):
        raw = last.get("extraction")
    else:
        attempt, raw = await _llm_round(ctx, state, attempt)
        if raw is None:
            return attempt
    # The replan plans the same problem again on purpose, with the slow system's budget.
    repeat = (None if kind is RepairKind.REPLAN
              else await asyncio.to_thread(_repeated, state, attempt, raw))
    if repeat is not None:
        return repeat
    return await run_planner_step(ctx.planner_slots, state.spec, attempt, raw,
                                  source=task_source(state.job.task, state.observation),
                                  budget=budget, cancel=cancel)


def _repeated(state: _State, attempt: Attempt, raw: Any) -> Attempt | None:
    """The round stopped before the planner (``no_progress``) when its problem is one the
    planner already ran on for this job, else None. Checking and mapping cost milliseconds and
    give the same text each time; planning it again could cost the whole planner budget."""
    try:
        checked = check_extraction(state.spec.model, raw)
    except PlanningError:
        return None
    if not checked.ok:
        return None  # it fails at Level 1 in the planner step, which never plans it
    problem = to_problem_pddl(state.spec.model, checked.extraction)
    if repo.pddl_sha256(problem) not in state.planned:
        return None
    message = ("the repair produced a problem identical to an earlier revision, already "
               "planned; not planned again")
    return replace(
        attempt, raw_extraction=raw, extraction=checked.extraction, problem_pddl=problem,
        diagnostics=(*attempt.diagnostics, *checked.diagnostics,
                     Diagnostic(2, "repeated_revision", message)),
        failure_reason=FailureReason.NO_PROGRESS, failure_message=message,
    )


async def _watch_lease(ctx: SlowContext, job_id: str, owner: str, cancel: threading.Event,
                       lost: asyncio.Event, round_task: asyncio.Future[Attempt]) -> None:
    """Renew the lease while a round runs; when the job is cancelled (or the lease is lost),
    stop the round at once: the planner is killed and a pending LLM call abandoned."""
    interval = min(max(ctx.lease_s / 3, 0.2), 1.0)  # cancel must act within about a second
    while not cancel.is_set():
        await asyncio.sleep(interval)
        async with ctx.sessions() as session:
            held = await repo.renew_lease(session, job_id=job_id, owner=owner, lease_s=ctx.lease_s)
            job = await repo.load_job(session, job_id=job_id)
            await session.commit()
        if not held:
            lost.set()
        if not held or (job is not None and job.cancel_requested):
            cancel.set()
            round_task.cancel()


async def _release(ctx: SlowContext, job_id: str, owner: str) -> None:
    async with ctx.sessions() as session:
        await repo.release_job(session, job_id=job_id, owner=owner)
        await session.commit()


async def run_slow_job(ctx: SlowContext, job_id: str, *, owner: str) -> str | None:
    """Work on a job until it is final or no longer ours. Returns the final status, or None when
    the job could not be claimed (already final, or another worker holds it)."""
    async with ctx.sessions() as session:
        claimed = await repo.claim_job(session, job_id=job_id, owner=owner, lease_s=ctx.lease_s)
        await session.commit()
    if not claimed:
        return None
    while True:
        async with ctx.sessions() as session:
            job = await repo.load_job(session, job_id=job_id)
            if job is None:
                return None
            if job.cancel_requested:
                await repo.finish_job(session, job_id=job_id, owner=owner,
                                      status=JobStatus.CANCELLED,
                                      failure_reason=str(FailureReason.CANCELLED),
                                      failure_message="cancelled by the client")
                await session.commit()
                return await _finished(ctx, job_id, JobStatus.CANCELLED)
            state = await _load_state(ctx, session, job)
            if state is None:
                await repo.finish_job(session, job_id=job_id, owner=owner,
                                      status=JobStatus.FAILED, failure_reason="unknown_domain",
                                      failure_message=f"domain '{job.domain_id}' no longer exists")
                await session.commit()
                return await _finished(ctx, job_id, JobStatus.FAILED)
            # In a thread: the policy may re-check a large extraction (a tenth of a second).
            decided = await asyncio.to_thread(_decide, ctx, state)
            if isinstance(decided, _Stop):
                # "slow" only once a slow round ran: a job no round touched stays as it was.
                await repo.finish_job(session, job_id=job_id, owner=owner,
                                      status=JobStatus.FAILED,
                                      system=DBSystem.SLOW if state.slow_rounds else None,
                                      failure_reason=str(decided.reason),
                                      failure_message=decided.message,
                                      repair_skipped=decided.repair_skipped,
                                      rounds_used=state.slow_rounds)
                await session.commit()
                return await _finished(ctx, job_id, JobStatus.FAILED)
            await session.commit()
        kind = decided.kind
        cancel, lost = threading.Event(), asyncio.Event()
        round_task = asyncio.ensure_future(run_round(ctx, state, kind, cancel))
        watcher = asyncio.create_task(_watch_lease(ctx, job_id, owner, cancel, lost, round_task))
        attempt: Attempt | None = None
        try:
            attempt = await round_task
        except asyncio.CancelledError:
            current = asyncio.current_task()
            if current is not None and current.cancelling():
                # This worker is shutting down: hand the job back so it resumes at once
                # elsewhere instead of waiting for the lease to run out.
                round_task.cancel()
                await asyncio.shield(_release(ctx, job_id, owner))
                raise
        finally:
            cancel.set()
            watcher.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await watcher
        if lost.is_set():
            return None  # another worker owns the job now; our round is discarded
        if attempt is None:
            continue  # the client cancelled mid-round: the next pass records it
        try:
            final = await _store_round(ctx, state, attempt, owner)
        except _LeaseLostError:
            return None
        if final is not None:
            return await _finished(ctx, job_id, final)
        if _unavailable(attempt) and state.slow_rounds + 1 < ctx.max_rounds:
            raise TransientJobError(attempt.failure_message)


def _unavailable(attempt: Attempt) -> bool:
    """True when the round failed only because the slow LLM could not be reached in time."""
    return any(call.transient and call.parsed is None for call in attempt.llm_calls)


@dataclass(frozen=True)
class _Stop:
    """The job ends failed without another round."""

    reason: FailureReason
    message: str
    repair_skipped: str | None = None
    """Why no repair ran, where none could (the failure is then the last attempt's own)."""


def _decide(ctx: SlowContext, state: _State) -> Repair | _Stop:
    """The next round for the job, or how it ends."""
    last = state.last or {}
    if last.get("failure_reason") == str(FailureReason.CANCELLED):
        return _Stop(FailureReason.CANCELLED, "cancelled")
    if state.slow_rounds and state.slow_rounds >= ctx.max_rounds:
        if last.get("failure_reason") == str(FailureReason.SLOW_LLM_ERROR):
            return _Stop(FailureReason.SLOW_LLM_ERROR,
                         f"the slow model gave no usable revision in {state.slow_rounds} round(s)")
        return _Stop(FailureReason.ROUNDS_EXHAUSTED,
                     f"no valid plan after {state.slow_rounds} repair round(s); "
                     f"last failure: {last.get('failure_reason')}")
    decision = _next_repair(ctx, state)
    if isinstance(decision, Repair):
        return decision
    # The root cause stays the last attempt's; only a job with no attempt has none to give.
    reason = state.failed.failure_reason or FailureReason.SLOW_MODEL_REQUIRED
    return _Stop(reason, state.last_failure_message or decision.why, decision.why)


async def _store_round(ctx: SlowContext, state: _State, attempt: Attempt, owner: str
                       ) -> JobStatus | None:
    job_id = state.job.id
    async with ctx.sessions() as session:
        # Checked in the transaction that writes the round: the lease may have run out since
        # the watcher last renewed it, and a round of a job another worker took over is dropped.
        # The UPDATE holds the job row until commit, so no claim can slip in between.
        if not await repo.renew_lease(session, job_id=job_id, owner=owner, lease_s=ctx.lease_s):
            await session.rollback()
            raise _LeaseLostError(job_id)
        stored = await store_attempt(session, job_id=job_id, attempt=attempt,
                                     parent_revision_id=state.last_revision_id)
        rounds = state.slow_rounds + 1
        if attempt.succeeded:
            done = await store_success(session, job_id=job_id, owner=owner, attempt=attempt,
                                       system=DBSystem.SLOW, rounds_used=rounds)
            await session.commit()
            return JobStatus.SUCCEEDED if done else None
        if attempt.failure_reason is FailureReason.CANCELLED:
            await repo.finish_job(session, job_id=job_id, owner=owner, status=JobStatus.CANCELLED,
                                  system=DBSystem.SLOW, failure_reason=str(FailureReason.CANCELLED),
                                  failure_message="cancelled by the client", rounds_used=rounds)
            await session.commit()
            return JobStatus.CANCELLED
        # A repeat is stopped before the planner (``_repeated``); one that got past it (the
        # earlier revision was never planned) is no progress all the same.
        stopped = attempt.failure_reason is FailureReason.NO_PROGRESS
        if stopped or (attempt.kind == RepairKind.LLM_REPAIR and not stored.revision_is_new
                       and stored.revision_id is not None):
            await repo.finish_job(
                session, job_id=job_id, owner=owner, status=JobStatus.FAILED,
                system=DBSystem.SLOW, failure_reason=str(FailureReason.NO_PROGRESS),
                failure_message=attempt.failure_message if stopped else
                "the repair produced a problem identical to an earlier revision",
                rounds_used=rounds,
            )
            await session.commit()
            return JobStatus.FAILED
        await repo.record_progress(session, job_id=job_id, owner=owner, rounds_used=rounds,
                                   system=DBSystem.SLOW)
        await session.commit()
    return None


async def _finished(ctx: SlowContext, job_id: str, status: JobStatus) -> str:
    if ctx.notify is not None:
        await ctx.notify(job_id)
    return str(status)
