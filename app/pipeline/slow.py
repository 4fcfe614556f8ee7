"""The slow system: repair a job that failed the fast path, in rounds, driven by diagnostics.

Each round is stored in its own transaction when it ends, so a worker that dies mid-round leaves
nothing half-written and the next worker redoes only that round. Order of rounds:

1. ``replan``: when the fast path only ran out of planner time, the same problem with the slow
   system's full planner budget (a timeout is not an extraction error).
2. ``deterministic_repair``: no LLM: the Level-1-checked extraction with its unfixable facts
   dropped, when that differs from what was tried.
3. ``llm_repair`` rounds with the slow LLM: diagnostics in words → revised extraction.

The job stops at the first validated plan, when the rounds are used up, when a revision repeats
an earlier one (no progress), or when it is cancelled.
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
from app.pipeline.observation import Observation, read_observation, with_observation
from app.pipeline.prompts import diagnostics_in_words, repair_messages
from app.pipeline.records import Attempt, FailureReason, System
from app.pipeline.store import store_attempt, store_success
from app.planning.diagnostics import Diagnostic
from app.planning.domain_library import DomainLibrary
from app.planning.domain_spec import DomainSpec
from app.planning.errors import PlanningError
from app.planning.extraction import Extraction
from app.planning.schema import extraction_schema
from app.planning.solve import SolverLimits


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
    last_revision_id: str | None
    slow_rounds: int
    kinds_done: frozenset[str]
    revisions: frozenset[str]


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
    if last is not None and basis is not None:
        last_info = {
            "extraction": basis.checked_extraction,
            "failure_reason": last.failure_reason,
            "diagnostics": [Diagnostic(d.level, d.code, d.message, subject=tuple(d.subject or ()))
                            for d in basis.diagnostics],
            "problem": next((r.pddl for r in revisions if r.id == basis.revision_id), None),
        }
    try:
        observation = read_observation(spec, job.observation)
    except PlanningError:
        observation = Observation()
    return _State(
        spec=spec, job=job, observation=observation, last=last_info,
        last_revision_id=revisions[-1].id if revisions else None,
        slow_rounds=sum(1 for a in attempts if a.system == DBSystem.SLOW),
        kinds_done=frozenset(a.kind for a in attempts),
        revisions=frozenset(r.sha256 for r in revisions),
    )


def _next_kind(ctx: SlowContext, state: _State) -> str | None:
    last = state.last or {}
    if last.get("failure_reason") == str(FailureReason.PLANNER_TIMEOUT) and (
        "replan" not in state.kinds_done
    ):
        return "replan"
    checked = last.get("extraction") or {}
    if (
        "deterministic_repair" not in state.kinds_done
        and last.get("failure_reason") == str(FailureReason.INVALID_EXTRACTION)
        # Level 1 already dropped what it could not fix; with goals left, the rest may solve.
        and isinstance(checked, dict) and checked.get("goal")
    ):
        return "deterministic_repair"
    if ctx.slow_llm is None:
        return None
    return "llm_repair"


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


async def run_round(ctx: SlowContext, state: _State, kind: str, cancel: threading.Event) -> Attempt:
    """Run one round of the given kind and return its attempt (not yet stored)."""
    number = state.slow_rounds + 1
    extractor = {"replan": "stored", "deterministic_repair": "repair", "llm_repair": "llm"}[kind]
    attempt = Attempt(system=System.SLOW, round=number, kind=kind, extractor=extractor)
    last = state.last or {}
    budget = PlannerBudget(limits=ctx.planner_limits)
    raw: Any
    if kind in ("replan", "deterministic_repair"):
        raw = last.get("extraction")
    else:
        attempt, raw = await _llm_round(ctx, state, attempt)
        if raw is None:
            return attempt
    return await run_planner_step(ctx.planner_slots, state.spec, attempt, raw, budget=budget,
                                  cancel=cancel)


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
            stop = _stop_reason(ctx, state)
            if stop is not None:
                reason, message = stop
                # The slow system decided this job's end, even with no round to run.
                await repo.finish_job(session, job_id=job_id, owner=owner,
                                      status=JobStatus.FAILED, system=DBSystem.SLOW,
                                      failure_reason=str(reason), failure_message=message,
                                      rounds_used=state.slow_rounds)
                await session.commit()
                return await _finished(ctx, job_id, JobStatus.FAILED)
            await session.commit()
        kind = _next_kind(ctx, state)
        assert kind is not None  # _stop_reason covers the no-LLM case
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


def _stop_reason(ctx: SlowContext, state: _State) -> tuple[FailureReason, str] | None:
    last = state.last or {}
    if last.get("failure_reason") == str(FailureReason.CANCELLED):
        return FailureReason.CANCELLED, "cancelled"
    if state.slow_rounds >= ctx.max_rounds:
        if last.get("failure_reason") == str(FailureReason.SLOW_LLM_ERROR):
            return FailureReason.SLOW_LLM_ERROR, (
                f"the slow model gave no usable revision in {state.slow_rounds} round(s)")
        return FailureReason.ROUNDS_EXHAUSTED, (
            f"no valid plan after {state.slow_rounds} repair round(s); "
            f"last failure: {last.get('failure_reason')}")
    if _next_kind(ctx, state) is None:
        return FailureReason.SLOW_MODEL_REQUIRED, (
            "the fast path failed and no deterministic repair applies; configure a slow model "
            "(DUPLEX_SLOW_LLM_BASE_URL) to repair this job")
    return None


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
        repeated = (
            attempt.problem_pddl is not None
            and repo.pddl_sha256(attempt.problem_pddl) in state.revisions
            and attempt.kind == "llm_repair"
        )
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
        if repeated or (attempt.kind == "llm_repair" and not stored.revision_is_new
                        and stored.revision_id is not None):
            await repo.finish_job(
                session, job_id=job_id, owner=owner, status=JobStatus.FAILED,
                system=DBSystem.SLOW, failure_reason=str(FailureReason.NO_PROGRESS),
                failure_message="the repair produced a problem identical to an earlier revision",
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
