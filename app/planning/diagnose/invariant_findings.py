"""Level-3 findings from the invariants: objects with no state, or with two states at once."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import replace
from typing import Any

from app.planning.diagnose.common import capped_diagnostic, object_types
from app.planning.diagnose.dead_actions import positive_literals
from app.planning.diagnose.invariants import InvariantGroup
from app.planning.diagnose.reachability import Exploration, added_predicates
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import Atom, ParsedTask

# --- invariant violations --------------------------------------------------------------------


def _effect_predicates(task: ParsedTask) -> frozenset[str]:
    return frozenset(
        eff.literal.predicate for action in task.fd_task.actions for eff in action.effects
    )


def _precondition_predicates(fd_task: Any) -> frozenset[str]:
    return frozenset(
        lit.predicate
        for action in fd_task.actions
        for lit in positive_literals(action.precondition)
    )


def invariant_violations(
    task: ParsedTask, exploration: Exploration, groups: Sequence[InvariantGroup], limit: int
) -> list[Diagnostic]:
    found: list[Diagnostic] = []
    added = added_predicates(exploration.fd_task)
    needed = _precondition_predicates(exploration.fd_task)
    goal_atoms = [lit.atom for lit in task.problem.goal or () if not lit.negated]
    static = frozenset(task.domain.predicates) - _effect_predicates(task)
    objects = sorted(object_types(task))
    for group in groups:
        # A group no action adds to is just "these atoms only ever go away": no invariant of
        # the world, and an empty one is no mistake.
        if not group.predicates() & added:
            continue
        if group.arity == 0:
            if not group.counts:
                found.append(_empty_group(group, goal_atoms, needed, limit))
        else:
            for position in range(group.arity):
                roles = _roles(group, position, exploration.fd_task, static)
                orphans = _orphans(group, position, objects, roles, task)
                if orphans:
                    found.append(
                        _stateless_objects(group, position, orphans, goal_atoms, needed, limit)
                    )
        crowded = _crowded_atoms(task, group)
        if crowded:
            found.append(
                capped_diagnostic(
                    "invariant_violation",
                    "these initial facts hold together although the domain allows at most one "
                    "of " + ", ".join(group.schematic(_placeholders(group.arity))) + " at a time",
                    crowded,
                    limit,
                    Severity.WARNING,
                )
            )
    # Errors (states the goal needs) first.
    found.sort(key=lambda d: d.severity is not Severity.ERROR)
    return found


def _placeholders(arity: int) -> tuple[str, ...]:
    return ("?o",) if arity == 1 else tuple(f"?o{i + 1}" for i in range(arity))


def _orphans(
    group: InvariantGroup,
    position: int,
    objects: Sequence[str],
    roles: frozenset[str],
    task: ParsedTask,
) -> list[str]:
    """Return the objects that fill parameter ``position`` of no instance with a true atom.

    Every instance with such an object starts empty and so stays empty. Only objects of the
    kind that fills that position are expected to: the declared type of an object that does,
    and the static classes (``roles``) every action giving an object this state demands of it.
    A room has no position, an unloadable box is never empty, and a gripper paired with
    another robot is no orphan.
    """
    filled = {params[position] for params, count in group.counts.items() if count > 0}
    allowed = _allowed_types(task, group, position)
    if allowed is None:
        return []
    classes = _static_classes(task)
    types = object_types(task)
    fitting = [
        name
        for name in objects
        if name not in filled
        and _fits(task, types.get(name, "object"), allowed)
        and roles <= classes.get(name, frozenset())
    ]
    if filled:
        kinds = {types.get(name) for name in filled}
        return [name for name in fitting if types.get(name) in kinds]
    # No peer has a state (every robot lost its position): fall back on the declared types
    # and roles, where they say more than "object".
    if not roles and (not allowed or any("object" in t for t in allowed)):
        return []
    return fitting


def _static_classes(task: ParsedTask) -> dict[str, frozenset[str]]:
    """Map each object to the static unary predicates true of it initially (its classes)."""
    static = set(task.domain.predicates) - _effect_predicates(task)
    classes: dict[str, set[str]] = defaultdict(set)
    for atom in task.problem.init:
        if len(atom.args) == 1 and atom.predicate in static:
            classes[atom.args[0]].add(atom.predicate)
    return {name: frozenset(c) for name, c in classes.items()}


def _roles(group: InvariantGroup, position: int, fd_task: Any, static: frozenset[str]) -> frozenset[str]:
    """Return the static unary predicates every action adding a group atom requires of the
    object at parameter ``position`` (``(item_loadable ?c)`` before something is put in ?c)."""
    result: set[str] | None = None
    for action in fd_task.actions:
        conditions = positive_literals(action.precondition)
        for eff in action.effects:
            part = group.invariant.predicate_to_part.get(eff.literal.predicate)
            if part is None or eff.literal.negated:
                continue
            variables = {
                str(eff.literal.args[pos]) for pos, arg in enumerate(part.args) if arg == position
            }
            required = {
                lit.predicate
                for lit in (*conditions, *positive_literals(eff.condition))
                if lit.predicate in static and len(lit.args) == 1 and str(lit.args[0]) in variables
            }
            result = required if result is None else result & required
    return frozenset(result or ())


def _allowed_types(task: ParsedTask, group: InvariantGroup, position: int) -> list[tuple[str, ...]] | None:
    """Return the declared argument types the parameter must fit in every part of the group."""
    result: list[tuple[str, ...]] = []
    for part in group.parts():
        signature = task.domain.predicates.get(part.predicate)
        if signature is None:
            return None
        for pos, arg in enumerate(part.args):
            if arg == position and pos < signature.arity:
                result.append(signature.arg_types[pos])
    return result


def _fits(task: ParsedTask, kind: str, allowed: Iterable[tuple[str, ...]]) -> bool:
    return all(task.domain.is_subtype(kind, types) for types in allowed)


def _consequence(blocked_goal: Sequence[Atom], required: bool, whom: str) -> str:
    if blocked_goal:
        return f"so goal atom(s) {', '.join(str(a) for a in blocked_goal[:3])} can never hold"
    if required:
        return f"so no action that needs one of them can ever run{whom}"
    return "and the domain never repairs that"


def _empty_group(
    group: InvariantGroup, goal_atoms: Sequence[Atom], needed: frozenset[str], limit: int
) -> Diagnostic:
    atoms = group.schematic(())
    blocked = [a for a in goal_atoms if group.matches(a, ())]
    required = bool(blocked) or bool(group.predicates() & needed)
    found = capped_diagnostic(
        "invariant_violation",
        f"none of {', '.join(atoms)} holds in the initial state, and no action can make one "
        f"true from none; {_consequence(blocked, required, '')}",
        atoms,
        limit,
        Severity.ERROR if blocked else Severity.WARNING,
    )
    return _suggesting(found, _ground(atoms), limit, "")


def _stateless_objects(
    group: InvariantGroup,
    position: int,
    orphans: Sequence[str],
    goal_atoms: Sequence[Atom],
    needed: frozenset[str],
    limit: int,
) -> Diagnostic:
    names = set(orphans)
    blocked = [a for a in goal_atoms if _mentions_at(group, a, position, names)]
    required = bool(blocked) or bool(group.predicates() & needed)
    placeholders = _placeholders(group.arity)
    pattern = ", ".join(group.schematic(placeholders))
    role = f" as {placeholders[position]}" if group.arity > 1 else ""
    peers = "other objects of their kind have one" if group.counts else "nor for their peers"
    found = capped_diagnostic(
        "invariant_violation",
        f"{len(orphans)} object(s) have no state: for them{role} none of {pattern} holds "
        f"initially ({peers}), and no action can make one "
        f"true; {_consequence(blocked, required, ' with them')}",
        orphans,
        limit,
        Severity.ERROR if blocked else Severity.WARNING,
    )
    # With one parameter every member is ground for a given object: each is a possible fix.
    members = ([atom for name in orphans[:limit] for atom in _ground(group.schematic((name,)))]
               if group.arity == 1 else [])
    return _suggesting(found, members, limit, " for each object" if len(orphans) > 1 else "")


def _ground(atoms: Sequence[str]) -> list[str]:
    return [atom for atom in atoms if "?" not in atom]


def _suggesting(found: Diagnostic, members: Sequence[str], limit: int, whom: str) -> Diagnostic:
    """Add the group's ground members as suggestions (any one of them per object fixes it)."""
    if not members:
        return found
    shown = list(members[: 3 * limit])
    which = shown[0] if len(shown) == 1 else f"one of {', '.join(shown)}"
    message = f"{found.message}. Suggestion: add {which}{whom}"
    return replace(found, message=message, suggest=tuple(shown))


def _mentions_at(group: InvariantGroup, atom: Atom, position: int, names: set[str]) -> bool:
    """Tell whether ``atom`` is in the group with one of ``names`` as parameter ``position``."""
    part = group.invariant.predicate_to_part.get(atom.predicate)
    if part is None:
        return False
    return any(arg == position and atom.args[pos] in names for pos, arg in enumerate(part.args))


def _crowded_atoms(task: ParsedTask, group: InvariantGroup) -> list[str]:
    """Return initial atoms of instances holding two or more at once, where that is unusual.

    Some invariants only say "never more than now" (many clear tiles); two at once is a
    mistake only where most instances hold exactly one, so single-instance groups are skipped.
    """
    if group.arity == 0:
        return []
    holding = [count for count in group.counts.values() if count > 0]
    singles = sum(1 for count in holding if count == 1)
    if singles < 2 or singles * 2 <= len(holding):
        return []
    crowded = {params for params, count in group.counts.items() if count > 1}
    return sorted(
        str(atom) for atom in task.problem.init for params in crowded if group.matches(atom, params)
    )
