"""A model's reading held against a second, independent reading of the same task text.

The offline reader (``rules``) reads a task in milliseconds and names every sentence it could
not read. Where it read the whole text (``complete``), a model's plan must also be valid on the
reader's problem: a model that states facts no sentence states (a worked example's, copied)
then fails there instead of being answered. Where it did not, the comparison is only reported.

``example_similarity`` is the other half: a model that answers the worked example's facts for a
task whose text is not the example's is refused before the planner, reading or not.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from app.planning.check import check_extraction
from app.planning.domains.spec import DomainSpec
from app.planning.mapper import to_problem_pddl
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.errors import PlanningError
from app.planning.model.extraction import Extraction, Number
from app.planning.rules.accounting import SENTENCE_READ, UNREAD, UNREAD_GOAL_SENTENCE
from app.planning.rules.extractor import RulesResult
from app.planning.validate import ValidationResult, validate_texts

READER = "rules"
"""The second reader's name in a corroboration (the offline rule-based reader)."""

COPIED_EXAMPLE_SIMILARITY = 0.95
"""The share of facts a model's extraction must have in common with the worked example's
(Jaccard, over objects, initial and goal facts) to be taken for a copy. The highest such share
of a true extraction of another task, over every shared benchmark suite, is 0.905 (tyreworld
p01: tests/planning/test_corroborate.py measures it)."""

_LISTED = 8


@dataclass(frozen=True)
class SecondReading:
    """The offline reader's reading of a task, Level-1 checked, and whether it read it all."""

    extraction: Extraction
    complete: bool
    """Every sentence was read or is filler, the goal part was read, and Level 1 found no error:
    only then may the reading refuse a model's plan."""
    unread: tuple[str, ...] = ()
    """The sentences the reader could not read (why it is not complete, when it is not)."""
    goal_complete: bool = False
    """Every goal sentence was read (the rest of the text may not be): its goal is the text's."""
    stated_in: tuple[tuple[str, str], ...] = ()
    """(fact, the sentence that states it) for every fact the reader read from a sentence."""


def second_reading(spec: DomainSpec, result: RulesResult, raw: Any) -> SecondReading:
    """The reading ``result`` of a task, ``raw`` being its extraction as the pipeline plans it
    (with an observation's facts merged in)."""
    unread = tuple(dict.fromkeys(
        d.subject[0] for d in result.diagnostics
        if d.code in UNREAD and d.severity is not Severity.INFO and d.subject
    ))
    errors = any(d.severity is Severity.ERROR for d in result.diagnostics)
    goal_unread = any(d.code == UNREAD_GOAL_SENTENCE and d.severity is not Severity.INFO
                      for d in result.diagnostics)
    stated_in = tuple(dict.fromkeys(
        (fact, d.subject[0]) for d in result.diagnostics
        if d.code == SENTENCE_READ and len(d.subject) > 1 for fact in d.subject[1:]
    ))
    try:
        checked = check_extraction(spec.model, raw)
    except PlanningError:
        return SecondReading(result.extraction, False, unread, stated_in=stated_in)
    goal_complete = not goal_unread and bool(checked.extraction.goal)
    complete = goal_complete and not unread and not errors and checked.ok
    return SecondReading(checked.extraction, complete, unread, goal_complete, stated_in)


@dataclass(frozen=True)
class Difference:
    """What one part (objects, init or goal) of two readings does not share."""

    only_model: tuple[str, ...] = ()
    only_reader: tuple[str, ...] = ()

    @property
    def empty(self) -> bool:
        return not self.only_model and not self.only_reader

    def to_json(self) -> dict[str, list[str]]:
        return {"only_model": list(self.only_model), "only_reader": list(self.only_reader)}

    @classmethod
    def between(cls, model: Sequence[str], reader: Sequence[str]) -> Difference:
        ours, theirs = set(model), set(reader)
        return cls(tuple(x for x in dict.fromkeys(model) if x not in theirs),
                   tuple(x for x in dict.fromkeys(reader) if x not in ours))


@dataclass(frozen=True)
class Corroboration:
    """A model's extraction beside the second reading: where they differ, and whether the
    model's plan holds on the second reading's problem."""

    complete: bool
    objects: Difference
    init: Difference
    goal: Difference
    unread: tuple[str, ...] = ()
    numbers: Difference = Difference()
    """The numeric values (``(= (road-length l1 l2) 5)``) the readings do not share: they set
    the plan's cost, not whether it holds."""
    plan_holds: bool | None = None
    """The plan is valid on the second reading's problem (its goal holds at the plan's end);
    None where that was not checked (an incomplete reading, or no plan yet)."""
    plan_failure: str = ""
    """The validator's reason where the plan does not hold on the second reading."""
    stated_in: tuple[tuple[str, str], ...] = ()
    """(fact, sentence) for the facts only the reader found: where the text states them."""
    reader: str = READER

    @property
    def agrees(self) -> bool:
        return (self.objects.empty and self.init.empty and self.goal.empty
                and self.numbers.empty)

    @property
    def corroborated(self) -> bool:
        """The plan holds under both readings, the second one complete, and they give it the
        same values (so the same cost)."""
        return self.complete and self.plan_holds is True and self.numbers.empty

    def to_json(self) -> dict[str, Any]:
        return {
            "reader": self.reader, "complete": self.complete, "agrees": self.agrees,
            "corroborated": self.corroborated, "plan_holds": self.plan_holds,
            "plan_failure": self.plan_failure, "unread": list(self.unread),
            "stated_in": dict(self.stated_in),
            "objects": self.objects.to_json(), "init": self.init.to_json(),
            "goal": self.goal.to_json(), "numbers": self.numbers.to_json(),
        }

    def disagreement(self) -> str:
        """The differing facts in words, for a diagnostic and the repair prompt."""
        parts: list[str] = []
        for name, diff in (("goal", self.goal), ("initial state", self.init),
                           ("objects", self.objects), ("numeric values", self.numbers)):
            for side, items in (("the model's only", diff.only_model),
                                ("the text's only", diff.only_reader)):
                if items:
                    more = f" and {len(items) - _LISTED} more" if len(items) > _LISTED else ""
                    parts.append(f"{name}, {side}: {', '.join(items[:_LISTED])}{more}")
        return "; ".join(parts) or "the readings state the same facts"


def _objects(extraction: Extraction) -> list[str]:
    return [f"{o.name} - {o.type}" if o.type else o.name for o in extraction.objects]


def _number(number: Number) -> str:
    return f"(= ({' '.join((number.function, *number.args))}) {number.value_text})"


def compare(model: Extraction, reading: SecondReading) -> Corroboration:
    """The fact-level difference of ``model`` (Level-1 checked) and ``reading``."""
    theirs = reading.extraction
    init = Difference.between([str(f) for f in model.init], [str(f) for f in theirs.init])
    goal = Difference.between([str(f) for f in model.goal], [str(f) for f in theirs.goal])
    missed = {*init.only_reader, *goal.only_reader}
    return Corroboration(
        complete=reading.complete,
        objects=Difference.between(_objects(model), _objects(theirs)),
        init=init, goal=goal, unread=reading.unread,
        numbers=Difference.between([_number(n) for n in model.numbers],
                                   [_number(n) for n in theirs.numbers]),
        stated_in=tuple((fact, sentence) for fact, sentence in reading.stated_in if fact in missed),
    )


def cross_validate(spec: DomainSpec, corroboration: Corroboration, reading: SecondReading,
                   plan: Sequence[str]) -> tuple[Corroboration, ValidationResult | None]:
    """``corroboration`` with ``plan`` checked on the second reading's problem, where that
    reading is complete; the validator's verdict there (None where it was not checked)."""
    if not reading.complete:
        return corroboration, None
    try:
        problem = to_problem_pddl(spec.model, reading.extraction)
    except PlanningError as exc:
        return _with(corroboration, False, f"the second reading cannot be planned: {exc}"), None
    verdict = validate_texts(spec.pddl_text, problem, list(plan))
    return _with(corroboration, verdict.valid, verdict.reason), verdict


def _with(corroboration: Corroboration, holds: bool, failure: str) -> Corroboration:
    return replace(corroboration, plan_holds=holds, plan_failure="" if holds else failure)


def confirms_goal(reading: SecondReading | None, model: Extraction) -> bool:
    """Whether a second reading that read every goal sentence states exactly the model's goal
    (which already holds), and, where it read the whole text, that goal holds in its initial
    state too: then "nothing to do" is what the text says, not a goal copied from the init."""
    if reading is None or not reading.goal_complete:
        return False
    theirs = reading.extraction
    if {str(f) for f in theirs.goal} != {str(f) for f in model.goal}:
        return False
    return theirs.goal_holds_initially() or not reading.complete


def readings_disagree(corroboration: Corroboration) -> Diagnostic:
    """The Level-2 finding for a plan that does not hold on a complete second reading."""
    message = (f"the plan does not hold on a second, complete reading of the task text "
               f"({corroboration.plan_failure or 'invalid there'}); the readings differ: "
               f"{corroboration.disagreement()}. State only facts the text states")
    subject = (*corroboration.goal.only_model, *corroboration.goal.only_reader,
               *corroboration.init.only_model, *corroboration.init.only_reader)
    return Diagnostic(2, "readings_disagree", message, Severity.ERROR, tuple(subject))


def _facts(extraction: Extraction) -> set[str]:
    return ({f"object {o.name}" for o in extraction.objects}
            | {f"init {f}" for f in extraction.init} | {f"goal {f}" for f in extraction.goal})


def _said(text: str) -> str:
    return " ".join(text.lower().split())


def example_similarity(spec: DomainSpec, model: Extraction, text: str) -> float | None:
    """The share of facts ``model`` (Level-1 checked) has in common with the worked example's
    (Jaccard), or None when ``text`` is the example's own task text (a copy is then right) or
    the domain has no worked example to copy."""
    if not spec.has_example or _said(text).startswith(_said(spec.example_task)):
        return None
    checked = check_extraction(spec.model, spec.example_extraction).extraction
    ours, example = _facts(model), _facts(checked)
    union = ours | example
    return len(ours & example) / len(union) if union else None


def copied_example(similarity: float) -> Diagnostic:
    """The Level-1 finding for an extraction that repeats the worked example's facts."""
    message = (f"the extraction repeats the worked example's facts ({similarity:.0%} of them "
               "the same), but the task is not the example: read this task's own text and "
               "state only the objects and facts it states")
    return Diagnostic(1, "copied_example", message, Severity.ERROR)
