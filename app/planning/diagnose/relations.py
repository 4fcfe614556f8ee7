"""Gaps in static relations the initial state states almost everywhere in both directions.

Maps list their links both ways, ``(connected a b)`` with ``(connected b a)``, or as a pair of
inverse predicates, ``(up t1 t2)`` with ``(down t2 t1)``. When nearly every fact of such a
relation has its counterpart, the few without one are likely an omission: a one-way link the
planner may use to go and never to come back, which no reachability test sees.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import replace

from app.planning.diagnose.common import capped_diagnostic
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import Atom, ParsedTask

_MIN_PAIRED = 3
"""Counterparts needed before a relation counts as one stated both ways."""
_MIN_SHARE = 0.8
"""The share of facts with a counterpart above which the rest are gaps."""


def _static_binary(task: ParsedTask) -> dict[str, set[tuple[str, str]]]:
    changed = {eff.literal.predicate for action in task.fd_task.actions for eff in action.effects}
    facts: dict[str, set[tuple[str, str]]] = defaultdict(set)
    for atom in task.problem.init:
        if len(atom.args) == 2 and atom.predicate not in changed:
            facts[atom.predicate].add((atom.args[0], atom.args[1]))
    return facts


def relation_gaps(task: ParsedTask, limit: int) -> list[Diagnostic]:
    """One warning per relation (or inverse pair) stated both ways except for a few facts,
    suggesting the missing counterparts."""
    facts = _static_binary(task)
    found: list[Diagnostic] = []
    names = sorted(facts)
    for i, first in enumerate(names):
        for second in names[i:]:
            there, back = facts[first], facts[second]
            paired = sum(1 for a, b in there if (b, a) in back)
            larger = max(len(there), len(back))
            if paired < _MIN_PAIRED or paired < _MIN_SHARE * larger or paired == larger:
                continue
            missing = sorted(
                {str(Atom(second, (b, a))) for a, b in there if (b, a) not in back}
                | {str(Atom(first, (b, a))) for a, b in back if (b, a) not in there}
            )
            if not missing:
                continue
            how = (f"({first} ?x ?y) with ({first} ?y ?x)" if first == second
                   else f"({first} ?x ?y) with ({second} ?y ?x)")
            diagnostic = capped_diagnostic(
                "relation_gap",
                f"the initial state states {how} for {paired} of {larger} pairs; the "
                f"counterparts of the others are missing, so a way there may have no way back. "
                f"Suggestion: add {', '.join(missing[:limit])}",
                missing,
                limit,
                Severity.WARNING,
            )
            found.append(replace(diagnostic, suggest=diagnostic.subject))
    return found
