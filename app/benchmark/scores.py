"""Extraction precision and recall against the ground-truth problem (Planetarium-style: a problem
can be solvable, its plan even valid, and still not the problem the text describes).

Objects are compared as (name, type) pairs, init facts as ground atoms, goal facts as ground
atoms with their sign; names are lowercased on both sides and nothing else is normalised, so a
name that only the count-naming rule would map onto the ground truth's is a mismatch. Domain
constants are not objects. Counts are kept (not only ratios) so a suite's scores are
micro-averaged: the sums of the counts over its tasks, then the ratios.
"""

from __future__ import annotations

from collections.abc import Collection, Hashable, Iterable
from dataclasses import dataclass
from typing import Any

from app.planning import Extraction
from app.planning.model import ProblemModel

SECTIONS = ("objects", "init", "goal")
UNTYPED = "object"
"""The type an extraction's untyped object is compared with (PDDL's root type)."""


def _ratio(matched: int, total: int, other: int) -> float:
    """``matched / total``; 0/0 counts as 1.0 only when the other set is empty too (exact match)."""
    if total:
        return matched / total
    return 1.0 if other == 0 else 0.0


@dataclass(frozen=True)
class SetScore:
    """One section compared as sets: how many extracted items are in the ground truth."""

    matched: int = 0
    extracted: int = 0
    truth: int = 0

    @property
    def precision(self) -> float:
        return _ratio(self.matched, self.extracted, self.truth)

    @property
    def recall(self) -> float:
        return _ratio(self.matched, self.truth, self.extracted)

    def __add__(self, other: SetScore) -> SetScore:
        return SetScore(self.matched + other.matched, self.extracted + other.extracted,
                        self.truth + other.truth)

    @classmethod
    def of(cls, extracted: Collection[Hashable], truth: Collection[Hashable]) -> SetScore:
        found, wanted = set(extracted), set(truth)
        return cls(len(found & wanted), len(found), len(wanted))

    def to_json(self) -> dict[str, Any]:
        return {"precision": round(self.precision, 4), "recall": round(self.recall, 4),
                "matched": self.matched, "extracted": self.extracted, "truth": self.truth}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> SetScore:
        return cls(int(data["matched"]), int(data["extracted"]), int(data["truth"]))


@dataclass(frozen=True)
class ExtractionScores:
    """Objects, init facts and goal facts of one extraction (or the sum of several)."""

    objects: SetScore = SetScore()
    init: SetScore = SetScore()
    goal: SetScore = SetScore()

    def __add__(self, other: ExtractionScores) -> ExtractionScores:
        return ExtractionScores(self.objects + other.objects, self.init + other.init,
                                self.goal + other.goal)

    def to_json(self) -> dict[str, Any]:
        return {name: getattr(self, name).to_json() for name in SECTIONS}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> ExtractionScores:
        """Read back what ``to_json`` wrote. Raises ``KeyError``/``TypeError``/``ValueError``."""
        return cls(*(SetScore.from_json(data[name]) for name in SECTIONS))


def total(scores: Iterable[ExtractionScores | None]) -> ExtractionScores | None:
    """The micro-average's counts: the sum of the scores given (None when none is given)."""
    present = [s for s in scores if s is not None]
    if not present:
        return None
    result = present[0]
    for score in present[1:]:
        result = result + score
    return result


def _atom(predicate: str, args: Iterable[str]) -> tuple[str, tuple[str, ...]]:
    return predicate.lower(), tuple(a.lower() for a in args)


def _object(name: str, type_: str | None) -> tuple[str, str]:
    return name.lower(), (type_ or UNTYPED).lower()


def score_extraction(extraction: Extraction, truth: ProblemModel, *,
                     constants: Collection[str] = ()) -> ExtractionScores | None:
    """Compare an extraction with the ground-truth problem; ``constants``: the domains' constant
    names, which are no objects on either side. None when the ground truth's goal is not a
    conjunction of literals (it has no goal facts to compare)."""
    if truth.goal is None:
        return None
    skip = {c.lower() for c in constants}
    objects = SetScore.of(
        {_object(o.name, o.type) for o in extraction.objects if o.name.lower() not in skip},
        {_object(name, type_) for name, type_ in truth.objects.items()
         if name.lower() not in skip},
    )
    init = SetScore.of({_atom(f.predicate, f.args) for f in extraction.init},
                       {_atom(a.predicate, a.args) for a in truth.init})
    goal = SetScore.of(
        {(*_atom(f.predicate, f.args), f.negated) for f in extraction.goal},
        {(*_atom(lit.atom.predicate, lit.atom.args), lit.negated) for lit in truth.goal},
    )
    return ExtractionScores(objects, init, goal)
