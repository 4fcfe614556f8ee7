"""The systems a benchmark compares, each reduced to one ``SystemRun``: a plan or why not.

``oracle`` (the ground truth's own facts through our pipeline: the ceiling any extractor can
reach), ``rules`` (the offline extractor), ``fast`` (the small LLM). ``full`` (fast, then the
slow system on failure) lives in ``app.benchmark.full``, the two LLM baselines in
``app.benchmark.baselines``. The plan is judged on the ground truth by the runner, never here.
"""

from __future__ import annotations

import asyncio
from collections.abc import Iterable
from dataclasses import dataclass

from app.benchmark.slow_db import SlowStore
from app.benchmark.suite import Suite, SuiteTask
from app.llm.client import LLMClient
from app.llm.records import LLMCallRecord
from app.outcomes import Extractor, FailureReason, RoundKind, System
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import FastContext, run_fast, run_planner_step
from app.pipeline.observation import read_observation, task_source
from app.pipeline.records import Attempt
from app.planning import DomainSpec, Extraction
from app.planning.improve import PlanQuality
from app.planning.model import parse_domain, parse_task, rename_problem_domain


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
    """The slow system's planner budget (DUPLEX_SLOW_PLANNER_TIME_LIMIT_S), for ``full``."""
    max_rounds: int = 4
    """The slow system's repair rounds (DUPLEX_MAX_REPAIR_ROUNDS)."""
    slow_store: SlowStore | None = None
    """The bench-private database ``full`` runs its slow jobs in; None when ``full`` is not run."""
    quality: PlanQuality = PlanQuality.FIRST
    """``--quality``: what the bench asks of a valid plan after it (``app.benchmark.improve``)."""
    quality_budget_s: float = 10.0
    """``--quality-budget``: the seconds an improvement of one plan may search."""

    def fast_context(self, *, use_llm: bool) -> FastContext:
        return FastContext(llm=self.llm if use_llm else None, planner_slots=self.planner_slots)


@dataclass(frozen=True)
class LLMUsage:
    """LLM calls and the tokens the server reported for them."""

    calls: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0

    @classmethod
    def of(cls, tokens: Iterable[tuple[int | None, int | None]]) -> LLMUsage:
        """Sum (prompt, completion) token pairs, one a call (None: the server said nothing)."""
        pairs = list(tokens)
        return cls(len(pairs), sum(p or 0 for p, _ in pairs), sum(c or 0 for _, c in pairs))

    @classmethod
    def of_records(cls, records: Iterable[LLMCallRecord]) -> LLMUsage:
        return cls.of((r.prompt_tokens, r.completion_tokens) for r in records)

    def __add__(self, other: LLMUsage) -> LLMUsage:
        return LLMUsage(self.calls + other.calls, self.prompt_tokens + other.prompt_tokens,
                        self.completion_tokens + other.completion_tokens)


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
    """The calls made in this process: every call, except the slow system's (``slow_usage``)."""
    slow_usage: LLMUsage = LLMUsage()
    """The slow system's calls (``full`` only), read back from its job's history."""
    extraction_s: float = 0.0
    """Time the LLM (or the rules) spent turning the task into facts or PDDL."""
    planning_s: float = 0.0
    """Planner time; for llm-as-planner the LLM's time writing the plan."""
    repair_s: float = 0.0
    """Wall time of the slow system's rounds (``full`` only)."""
    rounds: int = 0
    """Repair rounds the slow system used."""
    fast_status: str | None = None
    """``full`` only: ``ok`` when the fast attempt validated its plan, else its failure reason."""
    job_id: str | None = None
    """``full`` only: the slow job in the bench database, when the fast attempt failed."""
    extraction: Extraction | None = None
    """The facts the answer was planned from (after Level 1), scored against the ground truth;
    empty when the extractor produced none; None for a system that writes no facts."""
    corroborated: bool | None = None
    """As the job's ``corroborated``: the plan held on a complete second reading too."""
    problem_pddl: str | None = None
    """The problem the plan was made for, on the domain's own PDDL: what an improvement of the
    plan searches, as a job's does; None where the system planned on none (llm-as-planner)."""

    @property
    def usage(self) -> LLMUsage:
        """Every LLM call of the run, both systems'."""
        return LLMUsage.of_records(self.llm_calls) + self.slow_usage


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
        # An extractor that produced nothing scores as an empty extraction, not as no score.
        extraction=attempt.extraction if attempt.extraction is not None else Extraction(),
        corroborated=None if attempt.corroboration is None else attempt.corroboration.corroborated,
        problem_pddl=attempt.problem_pddl,
    )


def ground_truth_text(suite: Suite, task: SuiteTask) -> str:
    """The task's ground-truth problem, naming the suite domain (whatever it was written for)."""
    return rename_problem_domain(task.ground_truth, parse_domain(suite.domain_text).name)


async def run_oracle(ctx: BenchContext, spec: DomainSpec, suite: Suite,
                     task: SuiteTask) -> SystemRun:
    """The ground truth's facts through Level 1, the mapper, our domain and the planner."""
    reference = parse_task(suite.domain_text, ground_truth_text(suite, task))
    extraction = Extraction.from_problem(reference.problem)
    attempt = Attempt(system=System.FAST, round=0, kind=RoundKind.FAST, extractor=Extractor.ORACLE)
    # Grounded like any extractor's: the ground truth must pass the checks a success needs.
    source = task_source(task.text, read_observation(spec, task.observation))
    attempt = await run_planner_step(ctx.planner_slots, spec, attempt, extraction,
                                     source=source, budget=ctx.budget, cancel=None)
    return from_attempt(attempt, system_used="oracle")


async def run_fast_system(ctx: BenchContext, spec: DomainSpec, task: SuiteTask, *,
                          use_llm: bool) -> SystemRun:
    attempt = await run_fast(ctx.fast_context(use_llm=use_llm), spec, task.text,
                             task.observation, budget=ctx.budget)
    return from_attempt(attempt)
