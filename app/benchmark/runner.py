"""``duplex bench``: run systems over suites and judge each plan on the ground truth.

A task counts as solved only when the plan is valid on the **ground-truth** problem with the
suite's own domain, not merely on the problem the system extracted; an answered plan that is
invalid there is a wrong success. The facts the system planned from are scored against the
ground truth's (``app.benchmark.scores``), its cost against the task's best known cost
(``app.benchmark.cost``). With ``--quality improve|optimal`` a valid plan is then improved as the
service improves a job's (``app.benchmark.improve``). Tasks run one at a time, so
the timings are not skewed by each other; finished runs are kept in a ``TaskStore`` and skipped
when the run is resumed.
"""

from __future__ import annotations

import time
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass, replace

from app.benchmark.baselines import run_llm_as_planner, run_llm_plus_p
from app.benchmark.best_known import with_best_known
from app.benchmark.full import run_full
from app.benchmark.improve import improve_answer
from app.benchmark.outcome import (
    ERROR,
    INVALID_ON_GROUND_TRUTH,
    SOLVED,
    BenchReport,
    TaskOutcome,
    TaskResult,
)
from app.benchmark.progress import Progress
from app.benchmark.scores import ExtractionScores, score_extraction
from app.benchmark.store import TaskStore
from app.benchmark.suite import Suite, SuiteTask
from app.benchmark.systems import (
    BenchContext,
    SystemRun,
    ground_truth_text,
    run_fast_system,
    run_oracle,
)
from app.planning import DomainSpec, PlanningError, validate_texts
from app.planning.improve import PlanQuality
from app.planning.model import parse_task

SYSTEMS = ("oracle", "rules", "fast", "full", "llm-as-planner", "llm+p")
LLM_SYSTEMS = frozenset({"fast", "full", "llm-as-planner", "llm+p"})
"""Systems that need the fast LLM configured (DUPLEX_FAST_LLM_BASE_URL)."""

SystemFn = Callable[[BenchContext, DomainSpec, Suite, SuiteTask], Awaitable[SystemRun]]


async def _rules(ctx: BenchContext, spec: DomainSpec, suite: Suite, task: SuiteTask) -> SystemRun:
    return await run_fast_system(ctx, spec, task, use_llm=False)


async def _fast(ctx: BenchContext, spec: DomainSpec, suite: Suite, task: SuiteTask) -> SystemRun:
    return await run_fast_system(ctx, spec, task, use_llm=True)


async def _full(ctx: BenchContext, spec: DomainSpec, suite: Suite, task: SuiteTask) -> SystemRun:
    return await run_full(ctx, spec, task)


async def _llm_as_planner(ctx: BenchContext, spec: DomainSpec, suite: Suite,
                          task: SuiteTask) -> SystemRun:
    return await run_llm_as_planner(ctx, spec, task)


async def _llm_plus_p(ctx: BenchContext, spec: DomainSpec, suite: Suite,
                      task: SuiteTask) -> SystemRun:
    return await run_llm_plus_p(ctx, spec, task)


_RUNNERS: dict[str, SystemFn] = {
    "oracle": run_oracle,
    "rules": _rules,
    "fast": _fast,
    "full": _full,
    "llm-as-planner": _llm_as_planner,
    "llm+p": _llm_plus_p,
}


@dataclass(frozen=True)
class BenchJob:
    """One suite to run with one system, and the built-in domain its extractors use."""

    suite: Suite
    spec: DomainSpec
    system: str


def score(job: BenchJob, task: SuiteTask, run: SystemRun) -> ExtractionScores | None:
    """The run's facts against the ground truth's (None: the system writes no facts)."""
    if run.extraction is None:
        return None
    truth = parse_task(job.suite.domain_text, ground_truth_text(job.suite, task))
    constants = {*truth.domain.constants, *job.spec.model.constants}
    return score_extraction(run.extraction, truth.problem, constants=constants)


def judge(job: BenchJob, task: SuiteTask, run: SystemRun, elapsed: float) -> TaskOutcome:
    """Turn a system's answer into the task's outcome: is its plan valid on the ground truth,
    and how close are its facts to the ground truth's?"""
    suite, usage, slow = job.suite, run.usage, run.slow_usage
    base = TaskOutcome(
        id=task.id, status=run.failure or ERROR, valid=False, time_s=elapsed,
        message=run.message[:300], system_used=run.system_used or None,
        extraction_s=run.extraction_s, planning_s=run.planning_s, repair_s=run.repair_s,
        llm_calls=usage.calls, prompt_tokens=usage.prompt_tokens,
        completion_tokens=usage.completion_tokens, rounds=run.rounds,
        slow_llm_calls=slow.calls, slow_prompt_tokens=slow.prompt_tokens,
        slow_completion_tokens=slow.completion_tokens, fast_status=run.fast_status,
        job_id=run.job_id, gt_cost=task.gt_cost, extraction_scores=score(job, task, run),
        corroborated=run.corroborated,
    )
    if run.plan is None:
        return base
    plan = list(run.plan)
    # The system's one answer is the best plan it held, until an improvement finds a cheaper.
    base = replace(base, time_to_first_s=elapsed, time_to_best_s=elapsed)
    verdict = validate_texts(suite.domain_text, ground_truth_text(suite, task), plan)
    if not verdict.valid:
        return replace(base, status=INVALID_ON_GROUND_TRUTH, message=verdict.reason[:300],
                       plan_length=len(plan))
    return replace(base, status=SOLVED, valid=True, message="", plan_length=len(plan),
                   plan_cost=verdict.cost)


async def improve(ctx: BenchContext, job: BenchJob, task: SuiteTask, run: SystemRun,
                  judged: TaskOutcome, started: float) -> TaskOutcome:
    """``judged`` (the run's answer, valid on the ground truth) after the improvement of its
    plan: the plan held at the end, when the last cheaper one came, what was proven."""
    if judged.plan_cost is None:
        return judged
    searching = time.perf_counter()
    held = await improve_answer(ctx, job.spec, job.suite, task, run, cost=judged.plan_cost)
    outcome = replace(
        judged, quality_s=time.perf_counter() - searching, improvements=held.improvements,
        proven_optimal=held.proven_optimal, lower_bound=held.lower_bound,
        plan_length=len(held.plan), plan_cost=held.cost,
        time_to_best_s=(judged.time_to_best_s if held.found_at is None
                        else held.found_at - started))
    if held.invalid:
        # The service would hold this plan now: its answer is a wrong one.
        return replace(outcome, status=INVALID_ON_GROUND_TRUTH, valid=False, plan_cost=None,
                       proven_optimal=None, lower_bound=None,
                       message=f"improvement {held.improvements}'s plan is invalid on the "
                               f"ground truth: {held.invalid}"[:300])
    return outcome


async def run_task(ctx: BenchContext, job: BenchJob, task: SuiteTask) -> TaskOutcome:
    """Run one task once with the job's system and judge it, improving a valid plan as
    ``ctx.quality`` asks; never raises for a bad task."""
    started = time.perf_counter()
    searched = ctx.quality is not PlanQuality.FIRST
    budget = ctx.quality_budget_s if searched else None
    try:
        run = await _RUNNERS[job.system](ctx, job.spec, job.suite, task)
        judged = replace(judge(job, task, run, time.perf_counter() - started),
                         quality=str(ctx.quality), quality_budget_s=budget)
        if not (searched and judged.valid):
            return judged
        return await improve(ctx, job, task, run, judged, started)
    except (PlanningError, ValueError) as exc:
        return TaskOutcome(id=task.id, status=ERROR, valid=False,
                           time_s=time.perf_counter() - started,
                           message=f"{type(exc).__name__}: {exc}"[:300], gt_cost=task.gt_cost,
                           quality=str(ctx.quality), quality_budget_s=budget)


def _stored_as_asked(ctx: BenchContext, outcome: TaskOutcome | None) -> TaskOutcome | None:
    """A stored run, if it was run with the quality (and budget) asked now; else None: run it
    again (a first plan is no measure of an improvement, nor one budget of another)."""
    if outcome is None or outcome.quality != str(ctx.quality):
        return None
    if ctx.quality is not PlanQuality.FIRST and outcome.quality_budget_s != ctx.quality_budget_s:
        return None
    return outcome


async def run_jobs(
    ctx: BenchContext, jobs: Sequence[BenchJob], *, repeat: int = 1,
    store: TaskStore | None = None, progress: Progress | None = None,
) -> list[BenchReport]:
    """Run every job's tasks ``repeat`` times; runs already in ``store`` are not run again.
    Each task's best known cost is set over all the jobs' runs (``best_known.with_best_known``)."""
    if repeat < 1:
        raise ValueError(f"repeat must be at least 1, not {repeat}")
    store = store or TaskStore(None)
    reports: list[BenchReport] = []
    for job in jobs:
        results: list[TaskResult] = []
        for task in job.suite.tasks:
            runs: list[TaskOutcome] = []
            for run in range(repeat):
                outcome = _stored_as_asked(
                    ctx, store.load(job.suite.name, job.system, task.id, run))
                cached = outcome is not None
                if outcome is None:
                    outcome = await run_task(ctx, job, task)
                    store.save(job.suite.name, job.system, run, outcome)
                runs.append(outcome)
                if progress is not None:
                    label = f"{job.suite.name}/{job.system} {task.id}"
                    progress.step(label if repeat == 1 else f"{label} #{run + 1}", outcome,
                                  cached=cached)
            results.append(TaskResult(task.id, tuple(runs)))
        reports.append(BenchReport(suite=job.suite.name, system=job.system, domain=job.spec.id,
                                   problems=tuple(results)))
    return with_best_known(reports)
