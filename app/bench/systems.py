"""The systems a benchmark compares, each reduced to one ``SystemRun``: a plan or why not.

``oracle`` (the ground truth's own facts through our pipeline: the ceiling any extractor can
reach), ``rules`` (the offline extractor), ``fast`` (the small LLM), ``full`` (fast, then the
slow system on failure). The two LLM baselines live in ``app.bench.baselines``. The plan is
judged on the ground truth by the runner, never here.
"""

from __future__ import annotations

import asyncio
import importlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from app.bench.suite import Suite, SuiteTask
from app.llm.client import LLMClient
from app.llm.records import LLMCallRecord
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import FastContext, run_fast, run_planner_step
from app.pipeline.records import Attempt, FailureReason, System
from app.planning.domain_spec import DomainSpec
from app.planning.extraction import Extraction
from app.planning.pddl import parse_domain, parse_task, rename_problem_domain

SLOW_UNAVAILABLE = "slow system not available"


@dataclass(frozen=True)
class BenchContext:
    """What every system may use; one per benchmark run."""

    llm: LLMClient | None
    """The fast model (DUPLEX_FAST_LLM_*): the fast extractor and both baselines."""
    slow_llm: LLMClient | None
    """The slow model (DUPLEX_SLOW_LLM_*), for ``full``; None: deterministic repairs only."""
    planner_slots: asyncio.Semaphore
    budget: PlannerBudget
    """The planner budget of the fast path and the baselines."""
    slow_budget: PlannerBudget
    max_rounds: int = 4

    def fast_context(self, *, use_llm: bool) -> FastContext:
        return FastContext(llm=self.llm if use_llm else None, planner_slots=self.planner_slots)


@dataclass(frozen=True)
class SystemRun:
    """What one system produced for one task, before it is judged on the ground truth."""

    plan: tuple[str, ...] | None
    """None: the system produced no plan."""
    failure: str = ""
    """Why there is no plan (a ``FailureReason`` value or a baseline's own reason)."""
    message: str = ""
    system_used: str = ""
    """Which part produced the final answer: fast, slow, oracle, llm-as-planner, llm+p."""
    llm_calls: tuple[LLMCallRecord, ...] = ()
    extraction_s: float = 0.0
    """Time the LLM (or the rules) spent turning the task into facts or PDDL."""
    planning_s: float = 0.0
    """Planner time; for llm-as-planner the LLM's time writing the plan."""
    repair_s: float = 0.0
    """Wall time of the slow system's rounds (``full`` only)."""
    rounds: int = 0
    """Repair rounds the slow system used."""


def from_attempt(attempt: Attempt, *, system_used: str | None = None) -> SystemRun:
    """Reduce a pipeline attempt to what the benchmark judges and reports."""
    reason = None if attempt.succeeded else (attempt.failure_reason or FailureReason.INVALID_PLAN)
    return SystemRun(
        plan=attempt.plan if reason is None else None,
        failure="" if reason is None else str(reason),
        message="" if reason is None else attempt.failure_message,
        system_used=system_used or str(attempt.system),
        llm_calls=attempt.llm_calls,
        extraction_s=attempt.timings.get("extract_s", 0.0),
        planning_s=attempt.timings.get("planner_s", 0.0),
    )


def ground_truth_text(suite: Suite, task: SuiteTask) -> str:
    """The task's ground-truth problem, naming the suite domain (whatever it was written for)."""
    return rename_problem_domain(task.ground_truth, parse_domain(suite.domain_text).name)


async def run_oracle(ctx: BenchContext, spec: DomainSpec, suite: Suite,
                     task: SuiteTask) -> SystemRun:
    """The ground truth's facts through Level 1, the mapper, our domain and the planner."""
    reference = parse_task(suite.domain_text, ground_truth_text(suite, task))
    extraction = Extraction.from_problem(reference.problem)
    attempt = Attempt(system=System.FAST, round=0, kind="fast", extractor="oracle")
    attempt = await run_planner_step(ctx.planner_slots, spec, attempt, extraction,
                                     budget=ctx.budget, cancel=None)
    return from_attempt(attempt, system_used="oracle")


async def run_fast_system(ctx: BenchContext, spec: DomainSpec, task: SuiteTask, *,
                          use_llm: bool) -> SystemRun:
    attempt = await run_fast(ctx.fast_context(use_llm=use_llm), spec, task.text,
                             task.observation, budget=ctx.budget)
    return from_attempt(attempt)


async def run_full(ctx: BenchContext, spec: DomainSpec, task: SuiteTask) -> SystemRun:
    """Fast, then the slow system on failure (``app.pipeline.slow``, see ``_slow_entry``)."""
    first = await run_fast(ctx.fast_context(use_llm=True), spec, task.text, task.observation,
                           budget=ctx.budget)
    fast = from_attempt(first)
    if first.succeeded:
        return fast
    entry = _slow_entry()
    if entry is None:
        return SystemRun(plan=None, failure="error", message=SLOW_UNAVAILABLE,
                         system_used="fast", llm_calls=fast.llm_calls,
                         extraction_s=fast.extraction_s, planning_s=fast.planning_s)
    run_slow, slow_context = entry
    loop = asyncio.get_running_loop()
    started = loop.time()
    try:
        context = slow_context(llm=ctx.slow_llm, planner_slots=ctx.planner_slots,
                               max_rounds=ctx.max_rounds)
        result = await run_slow(context, spec, task.text, task.observation, first,
                                budget=ctx.slow_budget)
    except TypeError as exc:  # the slow module exists but speaks another interface
        return SystemRun(plan=None, failure="error", message=f"{SLOW_UNAVAILABLE}: {exc}",
                         system_used="fast")
    repair_s = loop.time() - started
    attempts = _attempts_of(result)
    if not attempts:
        return SystemRun(plan=None, failure=str(FailureReason.NO_PROGRESS),
                         message="the slow system made no attempt", system_used="slow",
                         llm_calls=fast.llm_calls, extraction_s=fast.extraction_s,
                         planning_s=fast.planning_s, repair_s=repair_s)
    last = attempts[-1]
    slow = from_attempt(last, system_used="slow")
    calls = fast.llm_calls + tuple(c for a in attempts for c in a.llm_calls)
    return SystemRun(
        plan=slow.plan, failure=slow.failure, message=slow.message, system_used="slow",
        llm_calls=calls, extraction_s=fast.extraction_s,
        planning_s=fast.planning_s + sum(a.timings.get("planner_s", 0.0) for a in attempts),
        repair_s=repair_s, rounds=max(a.round for a in attempts),
    )


def _slow_entry() -> tuple[Any, Any] | None:
    """``(run_slow, SlowContext)`` from ``app.pipeline.slow``, or None while it lacks them.

    The interface ``full`` expects: ``SlowContext(llm=LLMClient | None, planner_slots=Semaphore,
    max_rounds=int)`` and ``async run_slow(ctx, spec, task_text, observation, first_attempt, *,
    budget=PlannerBudget)`` returning the slow system's attempts (a sequence of ``Attempt``, or an
    object with ``.attempts``), the last one being its answer.
    """
    try:
        module = importlib.import_module("app.pipeline.slow")
    except ImportError:
        return None
    run_slow = getattr(module, "run_slow", None)
    slow_context = getattr(module, "SlowContext", None)
    if not callable(run_slow) or not callable(slow_context):
        return None
    return run_slow, slow_context


def _attempts_of(result: Any) -> Sequence[Attempt]:
    if isinstance(result, Attempt):
        return (result,)
    attempts = getattr(result, "attempts", result)
    if isinstance(attempts, Sequence):
        return tuple(a for a in attempts if isinstance(a, Attempt))
    return ()
