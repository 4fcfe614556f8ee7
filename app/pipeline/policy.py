"""Can a repair run for this attempt, and which? One pure decision for the request path and the
slow system alike, so that a job the request answers as final is exactly one the slow system
would not touch, and a job it queues is one the slow system works on. ``decide`` is the slow
system's whole choice over a job's history: that decision plus the stops of its own rounds.

The decision reads only what every stored attempt has: its failure reason, its extraction
before and after Level 1 and its error diagnostics (plus the repair kinds already tried, the
rounds left and whether a slow model is configured). A new kind of failure needs no case here:
it is repaired by the slow model when there is one, and otherwise ends the job at once with its
own reason.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from app.outcomes import FailureReason, RoundKind
from app.pipeline.records import Attempt
from app.planning import Diagnostic, Extraction, PlanningError, Severity, check_extraction
from app.planning.model import DomainModel

REPAIR_KINDS = (RoundKind.REPLAN, RoundKind.DETERMINISTIC_REPAIR, RoundKind.LLM_REPAIR)
"""The slow system's kinds of round, in the order it tries them."""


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

    kind: RoundKind


@dataclass(frozen=True)
class NoRepair:
    """No round can run; the job ends with its last attempt's failure."""

    why: str
    """In words, for the job's ``repair_skipped``."""


NO_SLOW_MODEL = ("no slow model is configured (DUPLEX_SLOW_LLM_BASE_URL) and no deterministic "
                 "repair applies")
NO_ROUND_LEFT = "no repair round is left (DUPLEX_MAX_REPAIR_ROUNDS)"
CANCELLED = "the job was cancelled"

_NAMES_BROKEN = frozenset({"glued_argument", "glued_object_name", "undeclared_object"})
"""Errors that say the extractor's names are garbage: dropping the facts that use them and
planning the rest would plan for a world nobody described; only a model can say what it meant."""


def repair_kinds(kinds: Iterable[RoundKind]) -> frozenset[RoundKind]:
    """The repair kinds among stored attempt kinds ("fast" and the like are not repairs)."""
    return frozenset(kind for kind in kinds if kind in REPAIR_KINDS)


def next_repair(model: DomainModel, failed: FailedAttempt, *, done: frozenset[RoundKind],
                slow_model: bool, rounds_left: int) -> Repair | NoRepair:
    """The round to run after ``failed``, or why none can run."""
    reason = failed.failure_reason
    if reason is FailureReason.CANCELLED:
        return NoRepair(CANCELLED)
    if rounds_left <= 0:
        return NoRepair(NO_ROUND_LEFT)
    if reason is FailureReason.PLANNER_TIMEOUT and RoundKind.REPLAN not in done:
        return Repair(RoundKind.REPLAN)
    if (reason is FailureReason.INVALID_EXTRACTION
            and RoundKind.DETERMINISTIC_REPAIR not in done and _level_one_repairs(model, failed)):
        return Repair(RoundKind.DETERMINISTIC_REPAIR)
    if slow_model:
        return Repair(RoundKind.LLM_REPAIR)
    return NoRepair(NO_SLOW_MODEL)


@dataclass(frozen=True)
class RoundOutcome:
    """What one stored slow round met, for the job's failure message."""

    round: int
    reason: FailureReason | None
    """None: a reason this version does not know."""
    message: str
    asked_model: bool
    """Whether the round called the slow model (``llm_repair``)."""

    @classmethod
    def of(cls, attempt: Attempt) -> RoundOutcome:
        return cls(attempt.round, attempt.failure_reason, attempt.failure_message,
                   attempt.kind is RoundKind.LLM_REPAIR)


ROUND_CAUSE_CHARS = 100
"""A round's cause in the job's summary: the first clause of its message, clipped to this."""
SUMMARY_CHARS = 1000
"""The whole summary of a job's rounds, at most (20 rounds of long causes would be 2 KB)."""


def rounds_summary(rounds: Sequence[RoundOutcome]) -> str:
    """Each round's reason and a short cause, alike neighbours merged: "rounds 1-2
    llm_timeout (the slow model gave no answer within 60 s, raise DUPLEX_LLM_TIMEOUT_S);
    round 3 unsolvable (...)". Empty for no rounds."""
    groups: list[tuple[int, int, str, str]] = []
    for outcome in rounds:
        reason = str(outcome.reason) if outcome.reason is not None else "failed"
        cause = _clip(outcome.message.split("; ", 1)[0].strip(), ROUND_CAUSE_CHARS)
        if groups and groups[-1][2:] == (reason, cause) and groups[-1][1] + 1 == outcome.round:
            groups[-1] = (groups[-1][0], outcome.round, reason, cause)
        else:
            groups.append((outcome.round, outcome.round, reason, cause))
    parts = [(f"round {first}" if first == last else f"rounds {first}-{last}")
             + f" {reason}" + (f" ({cause})" if cause else "")
             for first, last, reason, cause in groups]
    return _clip("; ".join(parts), SUMMARY_CHARS)


def _clip(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[:limit - 1].rstrip() + "…"


def slow_model_failure(rounds: Sequence[RoundOutcome], last: FailureReason | None
                       ) -> FailureReason:
    """Why the slow model gave no usable revision: ``llm_timeout`` when every round that asked
    it timed out (more time is the fix), else ``slow_llm_error``. Without the rounds, ``last``."""
    asked = [outcome for outcome in rounds if outcome.asked_model]
    if not asked:
        return FailureReason.LLM_TIMEOUT if last is FailureReason.LLM_TIMEOUT else (
            FailureReason.SLOW_LLM_ERROR)
    timed_out = all(outcome.reason is FailureReason.LLM_TIMEOUT for outcome in asked)
    return FailureReason.LLM_TIMEOUT if timed_out else FailureReason.SLOW_LLM_ERROR


def with_summary(message: str, rounds: Sequence[RoundOutcome]) -> str:
    """``message`` (the root cause) followed by what each round met, where the job had several
    rounds: after one, the message is that round's own."""
    return f"{message}; rounds: {rounds_summary(rounds)}" if len(rounds) > 1 else message


@dataclass(frozen=True)
class JobState:
    """What the slow system's decision reads of a job's stored history."""

    model: DomainModel
    last: FailedAttempt
    """The job's last attempt (``FailedAttempt(None)``: it has none)."""
    last_message: str | None
    """The last attempt's failure message."""
    slow_rounds: int
    """Rounds the slow system already stored for the job."""
    max_rounds: int
    """``DUPLEX_MAX_REPAIR_ROUNDS``."""
    kinds_done: frozenset[RoundKind]
    slow_model: bool
    """Whether a slow model is configured."""
    rounds: tuple[RoundOutcome, ...] = ()
    """The slow rounds stored so far, in order (for the failure message)."""


@dataclass(frozen=True)
class Stop:
    """The job ends failed without another round."""

    reason: FailureReason
    message: str
    repair_skipped: str | None = None
    """Why no repair ran, where none could (the failure is then the last attempt's own)."""


def decide(state: JobState) -> RoundKind | Stop:
    """The slow system's next round for a job, or how the job ends: ``next_repair``'s decision
    (the one the request made), after the stops only the slow system's own history can give."""
    reason = state.last.failure_reason
    if reason is FailureReason.CANCELLED:
        return Stop(FailureReason.CANCELLED, "cancelled")
    if state.slow_rounds and state.slow_rounds >= state.max_rounds:
        summary = rounds_summary(state.rounds)
        said = f": {summary}" if summary else ""
        if reason in (FailureReason.SLOW_LLM_ERROR, FailureReason.LLM_TIMEOUT):
            return Stop(slow_model_failure(state.rounds, reason),
                        f"the slow model gave no usable revision in {state.slow_rounds} "
                        f"round(s){said}")
        return Stop(FailureReason.ROUNDS_EXHAUSTED,
                    f"no valid plan after {state.slow_rounds} repair round(s)"
                    + (said or f"; last failure: {reason}"))
    decision = next_repair(state.model, state.last, done=state.kinds_done,
                           slow_model=state.slow_model,
                           rounds_left=state.max_rounds - state.slow_rounds)
    if isinstance(decision, Repair):
        return decision.kind
    # The root cause stays the last attempt's; only a job with no attempt has none to give.
    return Stop(reason or FailureReason.SLOW_MODEL_REQUIRED,
                with_summary(state.last_message or decision.why, state.rounds), decision.why)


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
