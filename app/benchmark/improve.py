"""``duplex bench --quality improve|optimal``: after a system's valid plan, the plan improvement
the service runs in the background (issue 29), run here in the foreground and timed.

The search is ``app.planning.improve``'s schedule (the anytime steps bounded by the best cost so
far, then the optimal step with the time left, the budget split by the quality's
``ANYTIME_SHARE``) on what a job's improvement searches: the problem the system planned with,
with the domain the service plans with, bounded by the plan's cost there. Each cheaper plan is
then validated on the task's ground truth with the suite's domain, as every answer is. A cheaper
plan invalid there is one the service would have put in the job's place: the run is a wrong
success, and the search stops. A proof or a lower bound is of the problem searched (the ground
truth's own for ``oracle``).
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass, replace

from app.benchmark.suite import Suite, SuiteTask
from app.benchmark.systems import BenchContext, SystemRun, ground_truth_text
from app.planning import DomainSpec, PlanningError, SolverLimits, validate_texts
from app.planning.improve import (
    MIN_STEP_S,
    PlanQuality,
    Schedule,
    Step,
    StepOutcome,
    advance,
    run_step,
    schedule,
)


@dataclass(frozen=True)
class Improvement:
    """What the improvement of one answered plan did."""

    plan: tuple[str, ...]
    """The plan held at the end: the answer, or the last cheaper plan found."""
    cost: int
    """``plan``'s cost on the ground truth."""
    improvements: int = 0
    """Cheaper plans found (each valid on the ground truth, but for an ``invalid`` last one)."""
    found_at: float | None = None
    """``time.perf_counter()`` when the last cheaper plan was found; None: none was."""
    proven_optimal: bool | None = None
    """No plan of the problem searched costs less than the one held (None: none was searched)."""
    lower_bound: int | None = None
    """No plan of the problem searched costs less than this (None: nothing is known)."""
    steps: int = 0
    """Planner runs made."""
    invalid: str = ""
    """Why the last cheaper plan is invalid on the ground truth ("": none is)."""


async def improve_answer(ctx: BenchContext, spec: DomainSpec, suite: Suite, task: SuiteTask,
                         run: SystemRun, *, cost: int) -> Improvement:
    """Improve ``run``'s plan, valid on the ground truth at ``cost``, within the context's
    quality budget. A system that planned on no problem of its own (``llm-as-planner``) has
    nothing a job's improvement could search: its plan stays as it is."""
    plan = tuple(run.plan or ())
    held = Improvement(plan, cost)
    problem = run.problem_pddl
    if ctx.quality is PlanQuality.FIRST or problem is None:
        return held
    try:
        searched = validate_texts(spec.pddl_text, problem, list(plan))
    except PlanningError:
        return held
    if not searched.valid or searched.cost is None:
        return held  # not a plan of the problem searched: no bound to search below
    bound = searched.cost
    if bound == 0:  # the goal held already: no plan costs less than the empty one
        return Improvement(plan, cost, proven_optimal=True, lower_bound=0)
    truth = ground_truth_text(suite, task)
    held = Improvement(plan, cost, proven_optimal=False)
    lower: int | None = None
    steps = schedule(Schedule.of(ctx.quality, ctx.quality_budget_s, now=time.monotonic()))
    scheduled = advance(steps, None)
    while scheduled is not None:
        step, until = scheduled
        ran = await _run(ctx, spec, problem, step, bound=bound, until=until)
        if ran is not None:
            held = replace(held, steps=held.steps + 1)
            if ran.improved and ran.cost is not None:
                bound, lower = ran.cost, ran.cost if ran.proven else lower
                held = _judged(held, suite.domain_text, truth, tuple(ran.result.plan))
                if held.invalid:
                    break
            elif ran.lower_bound is not None and (lower is None or ran.lower_bound > lower):
                lower = ran.lower_bound
            held = replace(held, lower_bound=lower,
                           proven_optimal=lower is not None and lower >= bound)
        scheduled = advance(steps, ran)
    return held


async def _run(ctx: BenchContext, spec: DomainSpec, problem: str, step: Step, *, bound: int,
               until: float) -> StepOutcome | None:
    """Run ``step`` under a planner slot until ``until``; None when too little time is left."""
    async with ctx.planner_slots:
        left = until - time.monotonic()
        if left < MIN_STEP_S:
            return None
        limits = SolverLimits(time_limit_s=left,
                              memory_limit_mb=ctx.budget.limits.memory_limit_mb)
        return await asyncio.to_thread(run_step, spec.pddl_text, problem, step, bound=bound,
                                       limits=limits)


def _judged(held: Improvement, domain_text: str, truth: str,
            plan: tuple[str, ...]) -> Improvement:
    """``held`` with the cheaper ``plan`` in place, judged on the ground truth."""
    verdict = validate_texts(domain_text, truth, list(plan))
    found = replace(held, plan=plan, improvements=held.improvements + 1,
                    found_at=time.perf_counter())
    if not verdict.valid or verdict.cost is None:
        return replace(found, invalid=verdict.reason or "invalid on the ground truth")
    return replace(found, cost=verdict.cost)
