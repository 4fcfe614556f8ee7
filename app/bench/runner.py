"""``duplex bench``: run a system over a suite and judge each plan on the ground truth.

A task counts as solved only when the plan is valid on the **ground-truth** problem with the
suite's own domain, not merely on the problem the system extracted.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from app.bench.suite import Suite, SuiteTask
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import FastContext, run_fast, run_planner_step
from app.pipeline.records import Attempt, FailureReason, System
from app.planning.domain_spec import DomainSpec
from app.planning.errors import PlanningError
from app.planning.extraction import Extraction
from app.planning.pddl import parse_domain, parse_task, rename_problem_domain
from app.planning.validate import validate_texts

SYSTEMS = ("oracle", "rules", "fast", "full", "llm-as-planner", "llm+p")


@dataclass(frozen=True)
class TaskOutcome:
    id: str
    status: str
    """solved | invalid_on_ground_truth | <failure reason> | error"""
    valid: bool
    time_s: float
    message: str = ""
    system_used: str | None = None
    extraction_s: float = 0.0
    planning_s: float = 0.0
    repair_s: float = 0.0
    llm_calls: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    rounds: int = 0
    plan_length: int | None = None
    gt_cost: int | None = None

    def to_json(self) -> dict[str, Any]:
        return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class BenchReport:
    suite: str
    system: str
    domain: str
    problems: tuple[TaskOutcome, ...] = field(default=())

    @property
    def solved(self) -> int:
        return sum(1 for p in self.problems if p.valid)

    def to_json(self) -> dict[str, Any]:
        total = len(self.problems)
        return {
            "suite": self.suite,
            "system": self.system,
            "domain": self.domain,
            "total": total,
            "solved": self.solved,
            "success_rate": round(self.solved / total, 4) if total else 0.0,
            "problems": [p.to_json() for p in self.problems],
        }


def _judge(suite: Suite, task: SuiteTask, spec: DomainSpec, attempt: Attempt, elapsed: float,
           extra: dict[str, Any] | None = None) -> TaskOutcome:
    calls = attempt.llm_calls
    base = TaskOutcome(
        id=task.id, status="", valid=False, time_s=elapsed, system_used=str(attempt.system),
        extraction_s=attempt.timings.get("extract_s", 0.0),
        planning_s=attempt.timings.get("planner_s", 0.0),
        llm_calls=len(calls),
        prompt_tokens=sum(c.prompt_tokens or 0 for c in calls),
        completion_tokens=sum(c.completion_tokens or 0 for c in calls),
        gt_cost=task.gt_cost, **(extra or {}),
    )
    if not attempt.succeeded:
        reason = attempt.failure_reason or FailureReason.INVALID_PLAN
        return replace(base, status=str(reason), message=attempt.failure_message[:300])
    problem = rename_problem_domain(task.ground_truth, parse_task_name(suite))
    verdict = validate_texts(suite.domain_text, problem, list(attempt.plan))
    if not verdict.valid:
        return replace(base, status="invalid_on_ground_truth", message=verdict.reason[:300],
                       plan_length=len(attempt.plan))
    return replace(base, status="solved", valid=True, plan_length=len(attempt.plan))


def parse_task_name(suite: Suite) -> str:
    """The suite domain's PDDL name, which its ground truths must declare."""
    return parse_domain(suite.domain_text).name


async def _oracle(ctx: FastContext, spec: DomainSpec, suite: Suite, task: SuiteTask,
                  budget: PlannerBudget) -> Attempt:
    reference = parse_task(suite.domain_text,
                           rename_problem_domain(task.ground_truth, parse_task_name(suite)))
    extraction = Extraction.from_problem(reference.problem)
    attempt = Attempt(system=System.FAST, round=0, kind="fast", extractor="oracle")
    return await run_planner_step(ctx.planner_slots, spec, attempt, extraction, budget=budget,
                                  cancel=None)


async def run_one(system: str, ctx: FastContext, spec: DomainSpec, suite: Suite,
                  task: SuiteTask, budget: PlannerBudget) -> TaskOutcome:
    """Run one task with one system and judge it on the ground truth."""
    started = time.perf_counter()
    try:
        if system == "oracle":
            attempt = await _oracle(ctx, spec, suite, task, budget)
        elif system in ("rules", "fast"):
            attempt = await run_fast(ctx, spec, task.text, task.observation, budget=budget)
        else:
            raise PlanningError(f"system '{system}' is not available in this runner")
        return _judge(suite, task, spec, attempt, time.perf_counter() - started)
    except PlanningError as exc:
        return TaskOutcome(id=task.id, status="error", valid=False,
                           time_s=time.perf_counter() - started, message=str(exc)[:300])


async def run_suite(
    system: str, ctx: FastContext, spec: DomainSpec, suite: Suite, budget: PlannerBudget,
    *, progress: Callable[[TaskOutcome], None] | None = None,
) -> BenchReport:
    outcomes: list[TaskOutcome] = []
    for task in suite.tasks:
        outcome = await run_one(system, ctx, spec, suite, task, budget)
        outcomes.append(outcome)
        if progress is not None:
            progress(outcome)
    return BenchReport(suite=suite.name, system=system, domain=spec.id, problems=tuple(outcomes))


def run_suite_sync(system: str, ctx_factory: Callable[[], FastContext], spec: DomainSpec,
                   suite: Suite, budget: PlannerBudget,
                   progress: Callable[[TaskOutcome], None] | None = None) -> BenchReport:
    async def main() -> BenchReport:
        return await run_suite(system, ctx_factory(), spec, suite, budget, progress=progress)

    return asyncio.run(main())
