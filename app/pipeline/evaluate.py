"""Check → map → solve → validate one extraction: the step both systems share.

Synchronous (it waits on the planner subprocess); the async callers run it in a worker thread
under the planner semaphore.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field, replace
from typing import Any

from app.outcomes import Extractor, FailureReason, RoundKind, System
from app.pipeline.records import Attempt
from app.planning import (
    Diagnostic,
    DomainSpec,
    Outcome,
    Severity,
    SolverLimits,
    TaskSource,
    check_extraction,
    ground_extraction,
    say_failure,
    say_plan,
    to_problem_pddl,
    validate_texts,
)
from app.planning.diagnose import outcome_diagnostics
from app.planning.downward.portfolio import solve_with
from app.planning.model import ExtractionFormatError

_OUTCOME_FAILURE = {
    Outcome.UNSOLVABLE: FailureReason.UNSOLVABLE,
    Outcome.TIMEOUT: FailureReason.PLANNER_TIMEOUT,
    Outcome.MEMOUT: FailureReason.PLANNER_MEMOUT,
    Outcome.INVALID_INPUT: FailureReason.PLANNER_ERROR,
    Outcome.ERROR: FailureReason.PLANNER_ERROR,
    Outcome.CANCELLED: FailureReason.CANCELLED,
}


_TRUSTED_EXTRACTORS = frozenset({Extractor.RULES, Extractor.ORACLE})


@dataclass(frozen=True)
class PlannerBudget:
    config: str | None = None
    """None: the domain's own planner config; a portfolio name runs that portfolio."""
    limits: SolverLimits = field(default_factory=SolverLimits)


def confirms_true_goal(attempt: Attempt) -> bool:
    """Tell whether this attempt's extractor may answer a goal that already holds with the
    empty plan: the rules (which read every goal sentence or fail), the ground truth, and a
    slow model's revision (the confirmation a fast model's such goal waits for)."""
    if attempt.extractor in _TRUSTED_EXTRACTORS:
        return True
    return attempt.system is System.SLOW and attempt.kind is RoundKind.LLM_REPAIR


def evaluate_extraction(
    spec: DomainSpec,
    attempt: Attempt,
    raw: Any,
    *,
    source: TaskSource,
    budget: PlannerBudget,
    cancel: threading.Event | None = None,
) -> Attempt:
    """Run Level 1, grounding against ``source``, the mapper, the planner and the validator on
    ``raw``; return the attempt filled in with every step's record and, on failure, the typed
    reason."""
    timings = dict(attempt.timings)
    started = time.perf_counter()
    try:
        checked = check_extraction(spec.model, raw)
    except ExtractionFormatError as exc:
        return replace(
            attempt, raw_extraction=raw, failure_reason=FailureReason.EXTRACTION_ERROR,
            failure_message=str(exc),
            diagnostics=(*attempt.diagnostics, Diagnostic(1, "extraction_format", str(exc))),
        )
    grounding = ground_extraction(spec, checked.extraction, source, renamed=checked.renamed)
    # The extractor's own errors count too: a goal sentence the rules could not read.
    found = (*attempt.diagnostics, *checked.diagnostics)
    timings["check_s"] = time.perf_counter() - started
    attempt = replace(attempt, raw_extraction=raw, extraction=checked.extraction,
                      diagnostics=(*found, *grounding), timings=timings)
    for diagnosed, reason in ((found, FailureReason.INVALID_EXTRACTION),
                              (grounding, FailureReason.UNGROUNDED_EXTRACTION)):
        errors = [d.message for d in diagnosed if d.severity is Severity.ERROR]
        if errors:
            return replace(attempt, failure_reason=reason, failure_message="; ".join(errors[:5]))
    problem = to_problem_pddl(spec.model, checked.extraction)
    attempt = replace(attempt, problem_pddl=problem)
    if checked.extraction.goal_holds_initially() and not confirms_true_goal(attempt):
        message = ("the goal already holds in the initial state as extracted, so the answer "
                   "would be the empty plan; a model's reading of such a task is confirmed "
                   "before it is answered: re-read the goal part of the task and correct the "
                   "goal if it was misread, or give the same extraction again to confirm it")
        return replace(
            attempt, failure_reason=FailureReason.GOAL_ALREADY_TRUE, failure_message=message,
            diagnostics=(*attempt.diagnostics, Diagnostic(
                2, "goal_already_true", message, Severity.ERROR,
                tuple(str(f) for f in checked.extraction.goal))),
        )
    if cancel is not None and cancel.is_set():
        return replace(attempt, failure_reason=FailureReason.CANCELLED, failure_message="cancelled")
    config = budget.config or spec.planner_config
    result = solve_with(spec.pddl_text, problem, config=config, limits=budget.limits, cancel=cancel)
    timings["planner_s"] = result.planner_time_s
    attempt = replace(attempt, solve=result, timings=timings)
    if result.outcome is not Outcome.SOLVED:
        return replace(
            attempt,
            failure_reason=_OUTCOME_FAILURE.get(result.outcome, FailureReason.PLANNER_ERROR),
            failure_message=result.message,
            diagnostics=(*attempt.diagnostics, *outcome_diagnostics(spec.pddl_text, problem, result.outcome)),
        )
    started = time.perf_counter()
    verdict = validate_texts(spec.pddl_text, problem, list(result.plan))
    timings["validate_s"] = time.perf_counter() - started
    attempt = replace(attempt, validation=verdict, timings=timings)
    if not verdict.valid:
        message = verdict.reason
        if verdict.failed_step is not None:
            message = say_failure(spec.glossary, verdict.failed_step, verdict.unsatisfied)
        return replace(
            attempt, failure_reason=FailureReason.INVALID_PLAN, failure_message=message,
            diagnostics=(*attempt.diagnostics,
                         Diagnostic(0, "invalid_plan", message, subject=verdict.unsatisfied)),
        )
    return replace(attempt, plan=result.plan, plan_words=tuple(say_plan(spec.glossary, result.plan)))

