"""Level-3 bookkeeping checks that need no translator pass: types, goal shape, stateless objects."""

from __future__ import annotations

from app.planning.diagnose.common import LEVEL, capped_diagnostic, holds, object_types
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import ParsedTask

# --- bookkeeping checks -----------------------------------------------------------------------


def undeclared_types(task: ParsedTask, limit: int) -> list[Diagnostic]:
    declared = task.domain.types
    bad = sorted(
        f"{name} - {kind}" for name, kind in task.problem.objects.items() if kind not in declared
    )
    if not bad:
        return []
    return [
        capped_diagnostic(
            "undeclared",
            f"{len(bad)} object(s) have a type the domain does not declare: "
            + ", ".join(bad[:limit]),
            [b.split(" - ", 1)[0] for b in bad],
            limit,
            Severity.ERROR,
        )
    ]


def type_mismatches(task: ParsedTask, limit: int) -> list[Diagnostic]:
    types = object_types(task)
    predicates = task.domain.predicates
    goal_atoms = [lit.atom for lit in task.problem.goal or ()]
    bad: list[str] = []
    for atom in (*task.problem.init, *goal_atoms):
        signature = predicates.get(atom.predicate)
        if signature is None or signature.arity != len(atom.args):
            continue
        for arg, allowed in zip(atom.args, signature.arg_types, strict=True):
            kind = types.get(arg)
            if (
                kind is not None
                and kind in task.domain.types
                and not (task.domain.is_subtype(kind, allowed))
            ):
                bad.append(f"{atom}")
                break
    bad = sorted(set(bad))
    if not bad:
        return []
    return [
        capped_diagnostic(
            "type_mismatch",
            f"{len(bad)} fact(s) give a predicate an argument of the wrong type; "
            "no action can use them",
            bad,
            limit,
            Severity.ERROR,
        )
    ]


def goal_already_true(task: ParsedTask) -> bool:
    goal = task.problem.goal
    init = set(task.problem.init)
    return bool(goal) and all(holds(lit, init) for lit in goal or ())


def goal_shape(task: ParsedTask, limit: int) -> list[Diagnostic]:
    goal = task.problem.goal
    if goal is None:
        return []
    if not goal:
        return [
            Diagnostic(
                level=LEVEL,
                code="no_goal",
                message="the problem has no goal; the task text surely asks for something",
            )
        ]
    if goal_already_true(task):
        return [
            Diagnostic(
                level=LEVEL,
                code="goal_already_true",
                message="every goal literal already holds in the initial state; "
                "the empty plan solves it",
                severity=Severity.INFO,
                subject=tuple(str(lit) for lit in goal[:limit]),
            )
        ]
    return []


def objects_without_state(task: ParsedTask, limit: int) -> list[Diagnostic]:
    mentioned = {arg for atom in task.problem.init for arg in atom.args}
    in_goal = {arg for lit in task.problem.goal or () for arg in lit.atom.args}
    missing = [name for name in task.problem.objects if name not in mentioned]
    if not missing:
        return []
    # Goal objects first: a goal about an object nothing is known of is the likelier mistake.
    ordered = sorted(missing, key=lambda name: (name not in in_goal, name))
    goal_count = sum(1 for name in missing if name in in_goal)
    note = f", {goal_count} of them named in the goal" if goal_count else ""
    patterns = _peer_patterns(task, ordered[0])
    peers = f"; objects of the same type appear in {', '.join(patterns)}" if patterns else ""
    return [
        capped_diagnostic(
            "object_without_state",
            f"{len(missing)} object(s) appear in no initial fact{note}; "
            f"their position or state was probably left out{peers}",
            ordered,
            limit,
            Severity.WARNING,
        )
    ]


_PEER_PATTERNS = 4


def _peer_patterns(task: ParsedTask, name: str) -> list[str]:
    """The initial facts other objects of ``name``'s type are in, written for ``name``:
    ``(dispenses dispenser2 ?)`` where ``dispenser1`` is in ``(dispenses dispenser1 ...)``."""
    types = object_types(task)
    kind = types.get(name)
    patterns: list[str] = []
    for atom in task.problem.init:
        for pos, arg in enumerate(atom.args):
            if arg != name and types.get(arg) == kind:
                args = ["?"] * len(atom.args)
                args[pos] = name
                pattern = "(" + " ".join((atom.predicate, *args)) + ")"
                if pattern not in patterns:
                    patterns.append(pattern)
    return patterns[:_PEER_PATTERNS]
