"""Can a repair run for this attempt, and which? One pure decision for the request path and the
slow system alike, so that a job the request answers as final is exactly one the slow system
would not touch, and a job it queues is one the slow system works on.

The decision reads only what every stored attempt has: its failure reason, its extraction
before and after Level 1 and its error diagnostics (plus the repair kinds already tried, the
rounds left and whether a slow model is configured). A new kind of failure needs no case here:
it is repaired by the slow model when there is one, and otherwise ends the job at once with its
own reason.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from app.outcomes import FailureReason
from app.pipeline.records import Attempt
from app.planning import Diagnostic, Extraction, PlanningError, Severity, check_extraction
from app.planning.model import DomainModel


class RepairKind(StrEnum):
    """The slow system's kinds of round, in the order it tries them."""

    REPLAN = "replan"
    """The same problem with the slow system's planner budget (the fast one ran out of time)."""
    DETERMINISTIC_REPAIR = "deterministic_repair"
    """No LLM: the Level-1-checked extraction, with the facts Level 1 could not fix dropped."""
    LLM_REPAIR = "llm_repair"
    """The slow model revises the extraction from the diagnostics."""


@dataclass(frozen=True)
class FailedAttempt:
    """What the decision reads of the attempt that failed last."""

    failure_reason: FailureReason | None
    """None: the job has no attempt yet."""
    extraction: Extraction | None = None
    """Level 1's checked extraction; None where the attempt got none."""
    raw_extraction: Any = None
    """The extraction as the extractor gave it, before Level 1."""
    errors: tuple[Diagnostic, ...] = ()
    """The attempt's error diagnostics, whoever reported them."""

    @classmethod
    def of(cls, attempt: Attempt) -> FailedAttempt:
        return cls(attempt.failure_reason, attempt.extraction, attempt.raw_extraction,
                   tuple(d for d in attempt.diagnostics if d.severity is Severity.ERROR))


@dataclass(frozen=True)
class Repair:
    """A round of this kind can run next."""

    kind: RepairKind


@dataclass(frozen=True)
class NoRepair:
    """No round can run; the job ends with its last attempt's failure."""

    why: str
    """In words, for the job's ``repair_skipped``."""


NO_SLOW_MODEL = ("no slow model is configured (DUPLEX_SLOW_LLM_BASE_URL) and no deterministic "
                 "repair applies")
NO_ROUND_LEFT = "no repair round is left (DUPLEX_MAX_REPAIR_ROUNDS)"
CANCELLED = "the job was cancelled"

_KIND_VALUES = frozenset(kind.value for kind in RepairKind)
_NAMES_BROKEN = frozenset({"glued_argument", "glued_object_name", "undeclared_object"})
"""Errors that say the extractor's names are garbage: dropping the facts that use them and
planning the rest would plan for a world nobody described; only a model can say what it meant."""


def repair_kinds(kinds: Iterable[str]) -> frozenset[RepairKind]:
    """The repair kinds among stored attempt kinds ("fast" and the like are not repairs)."""
    return frozenset(RepairKind(kind) for kind in kinds if kind in _KIND_VALUES)


def next_repair(model: DomainModel, failed: FailedAttempt, *, done: frozenset[RepairKind],
                slow_model: bool, rounds_left: int) -> Repair | NoRepair:
    """The round to run after ``failed``, or why none can run."""
    reason = failed.failure_reason
    if reason is FailureReason.CANCELLED:
        return NoRepair(CANCELLED)
    if rounds_left <= 0:
        return NoRepair(NO_ROUND_LEFT)
    if reason is FailureReason.PLANNER_TIMEOUT and RepairKind.REPLAN not in done:
        return Repair(RepairKind.REPLAN)
    if (reason is FailureReason.INVALID_EXTRACTION
            and RepairKind.DETERMINISTIC_REPAIR not in done and _level_one_repairs(model, failed)):
        return Repair(RepairKind.DETERMINISTIC_REPAIR)
    if slow_model:
        return Repair(RepairKind.LLM_REPAIR)
    return NoRepair(NO_SLOW_MODEL)


def _level_one_repairs(model: DomainModel, failed: FailedAttempt) -> bool:
    """Whether planning what Level 1 left of the extraction is a repair: every error was Level
    1's own (not the extractor's, e.g. a goal sentence it could not read), no goal fact was
    dropped (in both cases the rest is a different task, and its plan a wrong success), no
    name was garbage (``_NAMES_BROKEN``), and what is left, with a goal, passes Level 1 (an
    error it could not drop, such as a contradictory goal, would only recur)."""
    checked, raw = failed.extraction, failed.raw_extraction
    if checked is None or not checked.goal or raw is None:
        return False
    if any(d.code in _NAMES_BROKEN for d in failed.errors):
        return False
    try:
        given = raw if isinstance(raw, Extraction) else Extraction.from_json(raw)
        first = check_extraction(model, raw)
        again = check_extraction(model, checked)
    except PlanningError:
        return False
    if len(first.extraction.goal) < len(given.goal):
        return False
    level_one = {(d.code, d.message) for d in first.diagnostics if d.severity is Severity.ERROR}
    return again.ok and all((d.code, d.message) in level_one for d in failed.errors)
