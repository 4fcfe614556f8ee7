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
    Extraction,
    Outcome,
    SecondReading,
    Severity,
    SolverLimits,
    TaskSource,
    check_extraction,
    compare,
    confirms_goal,
    copied_example,
    cross_validate,
    example_similarity,
    ground_extraction,
    outcome_diagnostics,
    readings_disagree,
    say_failure,
    say_plan,
    solve_with,
    to_problem_pddl,
    validate_texts,
)
from app.planning.corroborate import COPIED_EXAMPLE_SIMILARITY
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
_UNREAD_BY_A_MODEL = frozenset({*_TRUSTED_EXTRACTORS, Extractor.OBSERVATION})
"""Extractors whose facts no model read: no second reading is held against them."""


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


GOAL_HOLDS_MESSAGE = ("the goal already holds in the initial state, and a second reading of "
                      "the task confirms it: nothing to do, the plan is empty")


def _model_answer(spec: DomainSpec, attempt: Attempt, checked: Extraction) -> Extraction:
    """What the model itself answered, Level-1 checked: before an observation's facts were
    merged in (a scene graph's facts would hide a copied example), else ``checked``."""
    if attempt.extractor is not Extractor.LLM or not attempt.llm_calls:
        return checked
    answer = attempt.llm_calls[0].parsed
    if attempt.kind is RoundKind.LLM_REPAIR and isinstance(answer, dict):
        answer = answer.get("extraction")
    try:
        return check_extraction(spec.model, answer).extraction
    except ExtractionFormatError:
        return checked


def evaluate_extraction(
    spec: DomainSpec,
    attempt: Attempt,
    raw: Any,
    *,
    source: TaskSource,
    budget: PlannerBudget,
    cancel: threading.Event | None = None,
    reading: SecondReading | None = None,
    goal_confirmed: bool = False,
) -> Attempt:
    """Run Level 1, grounding against ``source``, the mapper, the planner and the validator on
    ``raw``; return the attempt filled in with every step's record and, on failure, the typed
    reason.

    ``reading``: the offline reader's reading of the same text, held against a model's
    extraction (copied example, cross-validation of the plan); ignored for an extraction no
    model made. ``goal_confirmed``: a second model call re-read the goal part and gave the same
    goal, so a goal that already holds is answered with the empty plan."""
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
    by_model = attempt.extractor not in _UNREAD_BY_A_MODEL
    if not by_model:
        reading = None
    corroboration = None if reading is None else compare(checked.extraction, reading)
    attempt = replace(attempt, corroboration=corroboration)
    similarity = (example_similarity(spec, _model_answer(spec, attempt, checked.extraction),
                                     source.text) if by_model else None)
    # A complete reading that states the same facts is the text's word that they are this task's.
    if (similarity is not None and similarity >= COPIED_EXAMPLE_SIMILARITY
            and not (corroboration is not None and corroboration.complete and corroboration.agrees)):
        finding = copied_example(similarity)
        return replace(attempt, failure_reason=FailureReason.COPIED_EXAMPLE,
                       failure_message=finding.message, diagnostics=(*attempt.diagnostics, finding))
    problem = to_problem_pddl(spec.model, checked.extraction)
    attempt = replace(attempt, problem_pddl=problem)
    holds_initially = checked.extraction.goal_holds_initially()
    confirmed = goal_confirmed or confirms_goal(reading, checked.extraction)
    if holds_initially and not confirmed and not confirms_true_goal(attempt):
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
    if reading is not None and corroboration is not None:
        started = time.perf_counter()
        corroboration, _ = cross_validate(spec, corroboration, reading, result.plan)
        timings["cross_validate_s"] = time.perf_counter() - started
        attempt = replace(attempt, corroboration=corroboration, timings=timings)
        if corroboration.plan_holds is False:
            finding = readings_disagree(corroboration)
            return replace(attempt, failure_reason=FailureReason.READINGS_DISAGREE,
                           failure_message=finding.message,
                           diagnostics=(*attempt.diagnostics, finding))
    if holds_initially:
        attempt = replace(attempt, diagnostics=(*attempt.diagnostics, Diagnostic(
            2, "goal_already_true", GOAL_HOLDS_MESSAGE, Severity.INFO,
            tuple(str(f) for f in checked.extraction.goal))))
    return replace(attempt, plan=result.plan, plan_words=tuple(say_plan(spec.glossary, result.plan)))

