"""Deterministic mapper: a checked extraction → problem PDDL text.

Canonical output: the same extraction gives the same bytes whatever the order of its lists
(objects grouped by type, facts sorted). Names must already be PDDL-safe (Level 1 guarantees it);
the mapper refuses anything else rather than write text that could parse differently.
"""

from __future__ import annotations

from app.planning.model.errors import ExtractionFormatError
from app.planning.model.extraction import Extraction, Fact
from app.planning.model.names import is_safe
from app.planning.model.pddl import DomainModel

DEFAULT_PROBLEM_NAME = "task"


def _require_safe(name: str, what: str) -> str:
    if not is_safe(name):
        raise ExtractionFormatError(f"{what} '{name}' is not a PDDL-safe name (run Level 1 first)")
    return name


def _fact(fact: Fact) -> str:
    atom = "(" + " ".join((fact.predicate, *fact.args)) + ")"
    return f"(not {atom})" if fact.negated else atom


def _sort_key(fact: Fact) -> tuple[str, tuple[str, ...], bool]:
    return (fact.predicate, fact.args, fact.negated)


def to_problem_pddl(
    model: DomainModel, extraction: Extraction, *, problem_name: str = DEFAULT_PROBLEM_NAME
) -> str:
    """Write the problem PDDL for ``extraction`` against ``model``.

    Raises ``ExtractionFormatError`` when a name is unsafe or a predicate or type is unknown.
    """
    _require_safe(problem_name, "problem name")
    by_type: dict[str, set[str]] = {}
    for obj in extraction.objects:
        _require_safe(obj.name, "object")
        type_ = obj.type or "object"
        if type_ not in model.types:
            raise ExtractionFormatError(f"object '{obj.name}' has unknown type '{type_}'")
        by_type.setdefault(type_, set()).add(obj.name)
    for fact in (*extraction.init, *extraction.goal):
        if fact.predicate not in model.predicates:
            raise ExtractionFormatError(f"unknown predicate '{fact.predicate}'")
        for arg in fact.args:
            _require_safe(arg, "argument")
    for number in extraction.numbers:
        if number.function not in model.function_sigs:
            raise ExtractionFormatError(f"unknown function '{number.function}'")
        if not (number.value >= 0 and number.value.is_integer()):
            raise ExtractionFormatError(f"{number}: a cost must be a whole number >= 0")
        for arg in number.args:
            _require_safe(arg, "argument")

    lines = [f"(define (problem {problem_name})", f"  (:domain {model.name})"]
    lines.append("  (:objects")
    for type_ in sorted(by_type):
        lines.append(f"    {' '.join(sorted(by_type[type_]))} - {type_}")
    lines.append("  )")
    lines.append("  (:init")
    if model.has_action_costs:
        lines.append("    (= (total-cost) 0)")
    numbers = sorted(set(extraction.numbers), key=lambda n: (n.function, n.args, n.value))
    lines.extend(f"    {n}" for n in numbers)
    lines.extend(f"    {_fact(f)}" for f in sorted(set(extraction.init), key=_sort_key))
    lines.append("  )")
    goal = sorted(set(extraction.goal), key=_sort_key)
    lines.append("  (:goal (and")
    lines.extend(f"    {_fact(f)}" for f in goal)
    lines.append("  ))")
    if model.has_action_costs:
        lines.append("  (:metric minimize (total-cost))")
    lines.append(")")
    return "\n".join(lines) + "\n"
