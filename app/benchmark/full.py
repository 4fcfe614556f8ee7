"""``full``: the fast system, then on failure the real slow system, as the service runs them.

A failed fast attempt is stored into a job of the bench database exactly as ``POST /v1/plans``
stores it; ``run_with_retries`` (the in-process worker's job runner, around ``run_slow_job``) then
repairs the job in rounds; the job and its attempts are read back for the report. So the
benchmark measures the slow system itself (its stop rules, deterministic repairs and
``slow_model_required`` included), not a re-implementation of it.
"""

from __future__ import annotations

import time
from dataclasses import replace

from app.benchmark.slow_db import BENCH_TENANT, SlowStore
from app.benchmark.suite import SuiteTask
from app.benchmark.systems import BenchContext, LLMUsage, SystemRun, from_attempt
from app.db import repo
from app.db.enums import AttemptOutcome, JobStatus, System
from app.db.models import Attempt as AttemptRow
from app.db.models import Job
from app.pipeline.fast import run_fast
from app.pipeline.jobs import run_with_retries
from app.pipeline.records import Attempt
from app.pipeline.slow import SlowContext
from app.pipeline.store import store_attempt
from app.planning import DomainSpec, Extraction

FAST_OK = "ok"
JOB_NOT_FINAL = "error"
"""The job is not final after the slow system returned (it could not claim it): a runner error."""

def slow_context(ctx: BenchContext, store: SlowStore) -> SlowContext:
    return SlowContext(
        sessions=store.sessions, library=store.library, slow_llm=ctx.slow_llm,
        planner_slots=ctx.planner_slots, max_rounds=ctx.max_rounds,
        planner_limits=ctx.slow_budget.limits, lease_s=store.lease_s,
    )


async def queue_job(store: SlowStore, spec: DomainSpec, task: SuiteTask, first: Attempt) -> str:
    """Store the failed fast attempt into a new queued job, as the API does; return its id."""
    async with store.sessions() as session:
        job = await repo.create_job(session, tenant=BENCH_TENANT, domain_id=spec.id,
                                    task=task.text, observation=task.observation,
                                    status=JobStatus.QUEUED)
        await store_attempt(session, job_id=job.id, attempt=first, parent_revision_id=None)
        await repo.record_progress(session, job_id=job.id, owner=None, rounds_used=0,
                                   system=System.FAST)
        await session.commit()
        return job.id


async def repair(ctx: SlowContext, store: SlowStore, job_id: str) -> None:
    """Run the slow system on the job until it is final, retrying transient faults as the
    in-process queue does."""
    await run_with_retries(ctx, job_id, owner=store.owner)


async def read_back(store: SlowStore, job_id: str) -> tuple[Job, list[AttemptRow]]:
    async with store.sessions() as session:
        job = await repo.load_job(session, job_id=job_id)
        attempts = list(await repo.list_attempts(session, job_id))
    if job is None:
        raise ValueError(f"bench job {job_id} vanished from {store.path}")
    return job, attempts


def _final_extraction(attempts: list[AttemptRow]) -> Extraction | None:
    """The facts of the job's answer: the latest extraction stored up to its succeeded attempt
    (a re-plan reuses the one before it), else up to its last; None: no attempt stored one."""
    last = max((i for i, a in enumerate(attempts) if a.outcome == AttemptOutcome.SUCCEEDED),
               default=len(attempts) - 1)
    for attempt in reversed(attempts[:last + 1]):
        if attempt.checked_extraction is not None:
            return Extraction.from_json(attempt.checked_extraction)
    return None


def _plan_problem(job: Job, attempts: list[AttemptRow]) -> str | None:
    """The problem PDDL of the newest succeeded attempt that found the job's plan (what the
    service's improvement of the job searches)."""
    for attempt in reversed(attempts):
        if (attempt.outcome == AttemptOutcome.SUCCEEDED and attempt.plan == job.plan
                and attempt.revision is not None):
            return attempt.revision.pddl
    return None


def _slow_run(fast: SystemRun, job: Job, attempts: list[AttemptRow], repair_s: float
              ) -> SystemRun:
    slow = [a for a in attempts if a.system == System.SLOW]
    usage = LLMUsage.of((c.prompt_tokens, c.completion_tokens) for a in slow for c in a.llm_calls)
    planner_s = sum(float((a.timings or {}).get("planner_s", 0.0)) for a in slow)
    common = replace(
        fast, slow_usage=usage, planning_s=fast.planning_s + planner_s, repair_s=repair_s,
        rounds=job.rounds_used, job_id=job.id,
        # Which half gave the final answer: "slow" once a repair round ran, else still "fast"
        # (e.g. slow_model_required: the slow system stopped before its first round).
        system_used=str(System.SLOW if slow else System.FAST),
    )
    extraction = _final_extraction(attempts)
    if extraction is not None:
        common = replace(common, extraction=extraction)
    status = JobStatus(job.status)
    if status is JobStatus.SUCCEEDED:
        return replace(common, plan=tuple(job.plan or ()), failure="", message="",
                       corroborated=job.corroborated, problem_pddl=_plan_problem(job, attempts))
    if not status.is_final:
        return replace(common, plan=None, failure=JOB_NOT_FINAL,
                       message=f"the slow job {job.id} is still {status}")
    return replace(common, plan=None, failure=job.failure_reason or str(status),
                   message=job.failure_message or "")


async def run_full(ctx: BenchContext, spec: DomainSpec, task: SuiteTask) -> SystemRun:
    """Fast; on failure, the slow system on a job in the bench database."""
    first = await run_fast(ctx.fast_context(use_llm=True), spec, task.text, task.observation,
                           budget=ctx.budget)
    fast = from_attempt(first, system_used="fast")
    if first.succeeded:
        return replace(fast, fast_status=FAST_OK)
    fast = replace(fast, fast_status=fast.failure)
    store = ctx.slow_store
    if store is None:
        raise ValueError("full needs the bench database (BenchContext.slow_store)")
    job_id = await queue_job(store, spec, task, first)
    started = time.perf_counter()
    await repair(slow_context(ctx, store), store, job_id)
    repair_s = time.perf_counter() - started
    job, attempts = await read_back(store, job_id)
    return _slow_run(fast, job, attempts, repair_s)
