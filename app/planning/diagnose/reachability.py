"""Delete-relaxation reachability: the translator's exploration, and goal atoms out of reach."""

from __future__ import annotations

import contextlib
import copy
import io
import threading
from collections import defaultdict
from collections.abc import Iterable, Iterator, Mapping
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import Any

from fast_downward.translate import build_model, normalize, pddl_to_prolog
from fast_downward.translate import pddl as fd_pddl

from app.planning.diagnose.common import LEVEL, capped_diagnostic, holds
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import Atom, Literal, ParsedTask

# The translator keeps module-level state (option globals, name counters) and prints progress
# to stdout; one pass at a time keeps both sane when callers use worker threads.
TRANSLATOR_LOCK = threading.Lock()


# --- the translator pass ----------------------------------------------------------------------


@dataclass(frozen=True)
class Exploration:
    """What one delete-relaxed exploration of a (normalised copy of a) task yields."""

    fd_task: Any
    """The normalised copy; its actions are the keys of ``action_params``."""
    facts: Mapping[str, frozenset[tuple[str, ...]]]
    """Every relaxed-reachable atom by predicate, including ``=`` and ``type@T`` atoms."""
    action_params: Mapping[Any, tuple[tuple[str, ...], ...]]
    """Reachable parameter tuples of each normalised action (possibly none)."""
    goal_reachable: bool


def explore(task: ParsedTask, extra_init: Iterable[Atom] = ()) -> Exploration:
    """Run the delete-relaxed exploration, optionally with facts added to the initial state."""
    fd_task = _fresh_copy(task)
    fd_task.init.extend(fd_pddl.Atom(atom.predicate, atom.args) for atom in extra_init)
    with TRANSLATOR_LOCK, contextlib.redirect_stdout(io.StringIO()):
        normalize.normalize(fd_task)
        model = build_model.compute_model(pddl_to_prolog.translate(fd_task))
    facts: dict[str, set[tuple[str, ...]]] = defaultdict(set)
    params: dict[Any, list[tuple[str, ...]]] = {action: [] for action in fd_task.actions}
    goal_reachable = False
    for atom in model:
        predicate = atom.predicate
        if isinstance(predicate, fd_pddl.Action):
            params[predicate].append(tuple(atom.args[: len(predicate.parameters)]))
        elif predicate == "@goal-reachable":
            goal_reachable = True
        elif isinstance(predicate, str) and "$" not in predicate:
            facts[predicate].add(tuple(str(a) for a in atom.args))
    return Exploration(
        fd_task=fd_task,
        facts={p: frozenset(v) for p, v in facts.items()},
        action_params={a: tuple(v) for a, v in params.items()},
        goal_reachable=goal_reachable,
    )


def _fresh_copy(task: ParsedTask) -> Any:
    """Deep-copy the translator task, retyping objects of undeclared types as ``object``.

    The parser accepts ``(:objects x - nosuchtype)`` but the exploration would fail on it; the
    undeclared type itself is reported separately.
    """
    fd_task = copy.deepcopy(task.fd_task)
    declared = {t.name for t in fd_task.types}
    for obj in fd_task.objects:
        if obj.type_name not in declared:
            obj.type_name = "object"
    return fd_task


def relaxed_reachable_atoms(task: ParsedTask) -> frozenset[Atom]:
    """Return every atom of a domain predicate that holds in some delete-relaxed state.

    That is the initial atoms plus every atom some sequence of actions could add if no action
    ever deleted anything; an atom outside this set can never be true.
    """
    exploration = explore(task)
    return domain_atoms(task, exploration)


def goal_relaxed_reachable(task: ParsedTask) -> bool:
    """Tell whether the goal holds in some delete-relaxed state (the translator's own test:
    when it does not, the task is unsolvable)."""
    return explore(task).goal_reachable


def domain_atoms(task: ParsedTask, exploration: Exploration) -> frozenset[Atom]:
    predicates = task.domain.predicates
    return frozenset(
        Atom(predicate, args)
        for predicate, tuples in exploration.facts.items()
        if predicate in predicates
        for args in tuples
    )


# --- goal reachability ---------------------------------------------------------------------------


def _deleted_predicates(fd_task: Any) -> frozenset[str]:
    return frozenset(
        eff.literal.predicate
        for action in fd_task.actions
        for eff in action.effects
        if eff.literal.negated
    )


def added_predicates(fd_task: Any) -> frozenset[str]:
    return frozenset(
        eff.literal.predicate
        for action in fd_task.actions
        for eff in action.effects
        if not eff.literal.negated
    )


def unreachable_goal(
    task: ParsedTask, exploration: Exploration, reachable: frozenset[Atom], limit: int
) -> list[Diagnostic]:
    goal = task.problem.goal
    if goal is None:
        # A goal with richer connectives: only the translator's verdict on the whole formula.
        if exploration.goal_reachable:
            return []
        atoms = sorted(
            {
                str(atom)
                for atom in _condition_atoms(task.fd_task.goal)
                if atom not in reachable and not any(a.startswith("?") for a in atom.args)
            }
        )
        return [
            capped_diagnostic(
                "goal_unreachable",
                "the goal formula cannot be satisfied even ignoring delete effects; "
                "these ground atoms in it can never hold",
                atoms,
                limit,
                Severity.ERROR,
            )
        ]
    init = set(task.problem.init)
    deleted = _deleted_predicates(exploration.fd_task)
    unreachable = [str(lit) for lit in goal if not _reachable(lit, init, reachable, deleted)]
    if not unreachable:
        return []
    return [
        capped_diagnostic(
            "goal_unreachable",
            f"{len(unreachable)} of {len(goal)} goal literal(s) can never hold, even ignoring "
            "delete effects: no initial fact leads to them",
            unreachable,
            limit,
            Severity.ERROR,
        )
    ]


def _reachable(
    lit: Literal, init: AbstractSet[Atom], reachable: AbstractSet[Atom], deleted: frozenset[str]
) -> bool:
    """Tell whether a goal literal can hold in some relaxed state.

    A negated atom is out of reach only when it holds initially and no action deletes any
    atom of its predicate (the schematic test; conditional deletes count as deletes).
    """
    if lit.atom.predicate == "=":
        return holds(lit, init)
    if lit.negated:
        return lit.atom not in init or lit.atom.predicate in deleted
    return lit.atom in reachable


def _condition_atoms(condition: Any) -> Iterator[Atom]:
    """Yield the atoms a translator condition mentions (equality left out)."""
    if isinstance(condition, fd_pddl.Literal) and condition.predicate != "=":
        yield Atom(condition.predicate, tuple(str(a) for a in condition.args))
    for part in getattr(condition, "parts", ()):
        yield from _condition_atoms(part)


def relaxed_reachable_goal_note() -> Diagnostic:
    return Diagnostic(
        level=LEVEL,
        code="goal_relaxed_reachable",
        message="every goal atom is reachable when delete effects are ignored and no domain "
        "invariant is broken: the goal may be blocked by the order of actions (an object used "
        "up or a state that cannot be undone), a contradictory initial state, or the planner "
        "ran out of time",
        severity=Severity.INFO,
    )
