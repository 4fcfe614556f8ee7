"""The slow system: repair a job that failed the fast path, in rounds, driven by diagnostics.

This module claims a job, runs its rounds under a renewed lease and stores each: the round
itself is ``app.pipeline.rounds``, the choice of the next one ``app.pipeline.policy.decide``.
Each round is stored in its own transaction when it ends, so a worker that dies mid-round leaves
nothing half-written and the next worker redoes only that round. Order of rounds:

1. ``replan``: when the fast path only ran out of planner time, the same problem with the slow
   system's full planner budget (a timeout is not an extraction error).
2. ``deterministic_repair``: no LLM: the Level-1-checked extraction with its unfixable facts
   dropped, when that differs from what was tried.
3. ``llm_repair`` rounds with the slow LLM: diagnostics in words → revised extraction.

The job stops at the first validated plan, when the rounds are used up, when a revision repeats
one already planned (no progress: found before the planner runs, so a repeat costs no planner
time), or when it is cancelled. Which round comes next, and whether one can at all, is the
policy's ``next_repair``: the request path asks it too, and when no repair can run it answers
the job as failed at once; a job that reaches this system anyway ends the same way, with its
last attempt's reason and ``repair_skipped`` saying why.
"""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections.abc import Awaitable, Callable
from dataclasses import dataclass

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db import repo
from app.db.enums import JobStatus
from app.llm.client import LLMClient
from app.outcomes import FailureReason, RoundKind, System
from app.pipeline.domains import resolve_job_domain
from app.pipeline.policy import (
    RoundOutcome,
    Stop,
    decide,
    rounds_summary,
    slow_model_failure,
    with_summary,
)
from app.pipeline.records import Attempt
from app.pipeline.rounds import History, load_history, run_round
from app.pipeline.store import store_attempt, store_success
from app.planning import DomainLibrary, SolverLimits


class TransientJobError(Exception):
    """A fault worth retrying later (LLM 429/5xx/timeout, database gone): the queue retries.
    ``reason``: the job's failure reason should the retries run out."""

    def __init__(self, message: str,
                 reason: FailureReason = FailureReason.SLOW_LLM_ERROR) -> None:
        super().__init__(message)
        self.reason = reason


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
    succeeded: Callable[[str], Awaitable[None]] | None = None
    """Called with the id of a job this system finished succeeded (its plan improvement)."""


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
                                      failure_reason=FailureReason.CANCELLED,
                                      failure_message="cancelled by the client")
                await session.commit()
                return await _finished(ctx, job_id, JobStatus.CANCELLED)
            spec = await resolve_job_domain(session, ctx.library, job)
            if spec is None:
                await repo.finish_job(session, job_id=job_id, owner=owner,
                                      status=JobStatus.FAILED,
                                      failure_reason=FailureReason.UNKNOWN_DOMAIN,
                                      failure_message=f"domain '{job.domain_id}' no longer exists")
                await session.commit()
                return await _finished(ctx, job_id, JobStatus.FAILED)
            state = await load_history(session, job, spec, max_rounds=ctx.max_rounds,
                                       slow_model=ctx.slow_llm is not None)
            # In a thread: the policy may re-check a large extraction (a tenth of a second).
            decided = await asyncio.to_thread(decide, state.decision)
            if isinstance(decided, Stop):
                # "slow" only once a slow round ran: a job no round touched stays as it was.
                await repo.finish_job(session, job_id=job_id, owner=owner,
                                      status=JobStatus.FAILED,
                                      system=System.SLOW if state.slow_rounds else None,
                                      failure_reason=decided.reason,
                                      failure_message=decided.message,
                                      repair_skipped=decided.repair_skipped,
                                      rounds_used=state.slow_rounds)
                await session.commit()
                return await _finished(ctx, job_id, JobStatus.FAILED)
            await session.commit()
        cancel, lost = threading.Event(), asyncio.Event()
        round_task = asyncio.ensure_future(run_round(
            state, decided, llm=ctx.slow_llm, planner_slots=ctx.planner_slots,
            planner_limits=ctx.planner_limits, cancel=cancel))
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
            rounds = (*state.decision.rounds, RoundOutcome.of(attempt))
            raise TransientJobError(rounds_summary(rounds),
                                    slow_model_failure(rounds, attempt.failure_reason))


def _unavailable(attempt: Attempt) -> bool:
    """True when the round failed only because the slow LLM could not be reached in time."""
    return any(call.transient and call.parsed is None for call in attempt.llm_calls)


async def _store_round(ctx: SlowContext, state: History, attempt: Attempt, owner: str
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
                                       system=System.SLOW, rounds_used=rounds)
            await session.commit()
            return JobStatus.SUCCEEDED if done else None
        if attempt.failure_reason is FailureReason.CANCELLED:
            await repo.finish_job(session, job_id=job_id, owner=owner, status=JobStatus.CANCELLED,
                                  system=System.SLOW, failure_reason=FailureReason.CANCELLED,
                                  failure_message="cancelled by the client", rounds_used=rounds)
            await session.commit()
            return JobStatus.CANCELLED
        # A repeat is stopped before the planner (``_repeated``); one that got past it (the
        # earlier revision was never planned) is no progress all the same.
        stopped = attempt.failure_reason is FailureReason.NO_PROGRESS
        if stopped or (attempt.kind is RoundKind.LLM_REPAIR and not stored.revision_is_new
                       and stored.revision_id is not None):
            await repo.finish_job(
                session, job_id=job_id, owner=owner, status=JobStatus.FAILED,
                system=System.SLOW, failure_reason=FailureReason.NO_PROGRESS,
                failure_message=with_summary(
                    attempt.failure_message if stopped else
                    "the repair produced a problem identical to an earlier revision",
                    (*state.decision.rounds, RoundOutcome.of(attempt))),
                rounds_used=rounds,
            )
            await session.commit()
            return JobStatus.FAILED
        await repo.record_progress(session, job_id=job_id, owner=owner, rounds_used=rounds,
                                   system=System.SLOW)
        await session.commit()
    return None


async def _finished(ctx: SlowContext, job_id: str, status: JobStatus) -> str:
    if status is JobStatus.SUCCEEDED and ctx.succeeded is not None:
        await ctx.succeeded(job_id)
    if ctx.notify is not None:
        await ctx.notify(job_id)
    return str(status)
