"""Object types for the rule-based extractor, from declarations, signatures and names.

An object's type is, in order of trust: what the text declares ("b1 is a block", "3 places:
p1, p2, p3"); else the most specific type consistent with every argument position the object
fills in the facts read so far (``meet``); the type its name spells out ("room1" → room) refines
that when it is consistent with all of them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from app.planning.model.pddl import ArgTypes, DomainModel

ROOT = "object"


def depth(model: DomainModel, type_name: str) -> int:
    """Return how far below ``object`` a type sits (``object`` is 0)."""
    return len(model.ancestors(type_name)) - 1


def fits(model: DomainModel, type_name: str, allowed: ArgTypes) -> bool:
    return model.is_subtype(type_name, allowed)


def overlaps(model: DomainModel, type_name: str, allowed: ArgTypes) -> bool:
    """Tell whether some object of ``type_name`` may fill an argument of ``allowed`` types."""
    return fits(model, type_name, allowed) or any(
        model.is_subtype(a, (type_name,)) for a in allowed
    )


def meet(model: DomainModel, constraints: Sequence[ArgTypes]) -> str | None:
    """Return the most specific type among the constraints' own types that satisfies all of them.

    ``object`` when there are no constraints; None when no type satisfies them all (a conflict).
    """
    if not constraints:
        return ROOT
    candidates: list[str] = []
    for allowed in constraints:
        candidates.extend(t for t in allowed if t not in candidates)
    good = [t for t in candidates if all(fits(model, t, c) for c in constraints)]
    if not good:
        return None
    return max(good, key=lambda t: depth(model, t))


@dataclass(frozen=True)
class TypeEvidence:
    declared: Mapping[str, str]
    constraints: Mapping[str, tuple[ArgTypes, ...]]
    hints: Mapping[str, str]


@dataclass(frozen=True)
class TypeVerdict:
    type_name: str
    evidence: bool
    """False when nothing but ``object`` is known (no declaration, hint or typed position)."""
    conflict: bool


def infer_type(model: DomainModel, name: str, evidence: TypeEvidence) -> TypeVerdict:
    """Decide one object's type from the evidence gathered so far."""
    constraints = evidence.constraints.get(name, ())
    declared = evidence.declared.get(name)
    if declared is not None:
        ok = all(fits(model, declared, c) for c in constraints)
        return TypeVerdict(declared, True, not ok)
    joined = meet(model, constraints)
    hint = evidence.hints.get(name)
    if hint is not None and all(fits(model, hint, c) for c in constraints) and (
        joined is None or fits(model, hint, (joined,))
    ):
        return TypeVerdict(hint, True, False)
    if joined is None:
        first = constraints[0][0]
        return TypeVerdict(first, True, True)
    return TypeVerdict(joined, joined != ROOT, False)
