"""Level-3 diagnostics: why the planner found no plan, in terms the repair prompt can act on.

A bare "no plan" tells the slow system nothing. This module explains a failed solve from the
problem itself, without searching:

- **delete-relaxation reachability** (the translator's own Datalog exploration, as Fast Downward
  runs it before grounding): goal atoms that no sequence of actions can reach even when nothing is
  ever deleted, and action schemas without a single reachable ground instance, each with a
  minimal set of its preconditions that never hold (together);
- **domain invariants** (the translator's invariant synthesis): objects with no state at all in a
  group the domain keeps at "at most one" (a block neither on something, on the table, nor held:
  since every action that adds such an atom must delete one, a group that starts empty stays
  empty forever), and objects with two states at once;
- plain bookkeeping: objects in no initial fact, objects of undeclared types, facts whose
  arguments have the wrong type, an empty goal, a goal that already holds.

Everything here is pure and synchronous. The translator normalises (mutates) the task it works
on, so every pass runs on a deep copy of ``ParsedTask.fd_task``.
"""

from __future__ import annotations

from collections import Counter

from app.planning.diagnose.bookkeeping import (
    goal_already_true,
    goal_shape,
    objects_without_state,
    type_mismatches,
    undeclared_types,
)
from app.planning.diagnose.common import LEVEL, parse_atom
from app.planning.diagnose.dead_actions import never_applicable
from app.planning.diagnose.invariant_findings import invariant_violations
from app.planning.diagnose.invariants import find_groups, invariant_groups
from app.planning.diagnose.reachability import (
    Exploration,
    domain_atoms,
    explore,
    relaxed_reachable_atoms,
    relaxed_reachable_goal_note,
    unreachable_goal,
)
from app.planning.diagnose.relations import relation_gaps
from app.planning.diagnose.root_cause import missing_initial_facts
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import Atom, ParsedTask

__all__ = [
    "MAX_DIAGNOSTICS",
    "diagnose_unsolved",
    "invariant_groups",
    "relaxed_reachable_atoms",
]

MAX_DIAGNOSTICS = 12
"""A repair prompt stays readable with about a dozen findings; the rest are summarised."""


# --- the diagnosis -------------------------------------------------------------------------------


def diagnose_unsolved(task: ParsedTask, *, limit: int = 10) -> tuple[Diagnostic, ...]:
    """Explain why ``task`` has (or may have) no plan, most telling findings first.

    Each diagnostic lists at most ``limit`` subjects and says how many it left out; at most
    ``MAX_DIAGNOSTICS`` are returned, the last one summarising any that did not fit. When the
    translator's analysis itself fails, the findings that do not need it are still returned,
    with a warning saying so.
    """
    if limit < 1:
        raise ValueError("limit must be at least 1")
    found: list[Diagnostic] = []
    found.extend(undeclared_types(task, limit))
    found.extend(type_mismatches(task, limit))
    found.extend(goal_shape(task, limit))
    try:
        exploration = explore(task)
    except (Exception, SystemExit) as exc:  # the translator exits on some malformed inputs
        found.append(_analysis_failed("reachability", exc))
        found.extend(objects_without_state(task, limit))
        return _cap(found)
    reachable = domain_atoms(task, exploration)
    goal_found = unreachable_goal(task, exploration, reachable, limit)
    try:
        groups = find_groups(task, exploration)
    except (Exception, SystemExit) as exc:
        groups = ()
        found.append(_analysis_failed("invariant", exc))
    invariant_found = invariant_violations(task, exploration, groups, limit)
    found.extend(goal_found)
    if goal_found:
        preferred = {parse_atom(f) for d in invariant_found for f in d.suggest}
        found.extend(_root_cause(task, exploration, limit, frozenset(preferred)))
    found.extend(invariant_found)
    found.extend(objects_without_state(task, limit))
    found.extend(relation_gaps(task, limit))
    found.extend(never_applicable(task, exploration, limit))
    if (
        not goal_found
        and task.problem.goal != ()
        and not goal_already_true(task)
        and not any(d.severity is Severity.ERROR for d in invariant_found)
    ):
        found.append(relaxed_reachable_goal_note())
    return _cap(found)


def _root_cause(task: ParsedTask, exploration: Exploration, limit: int,
                preferred: frozenset[Atom]) -> list[Diagnostic]:
    try:
        return missing_initial_facts(task, exploration, limit, preferred)
    except (Exception, SystemExit) as exc:  # the translator exits on some malformed inputs
        return [_analysis_failed("root-cause", exc)]


def _analysis_failed(what: str, exc: BaseException) -> Diagnostic:
    return Diagnostic(
        level=LEVEL,
        code="analysis_failed",
        message=f"the {what} analysis could not run ({type(exc).__name__}: {exc}); "
        "the other findings are incomplete",
        severity=Severity.WARNING,
    )


def _cap(found: list[Diagnostic]) -> tuple[Diagnostic, ...]:
    if len(found) <= MAX_DIAGNOSTICS:
        return tuple(found)
    kept, dropped = found[: MAX_DIAGNOSTICS - 1], found[MAX_DIAGNOSTICS - 1 :]
    codes = Counter(d.code for d in dropped)
    summary = ", ".join(f"{code} x{n}" for code, n in sorted(codes.items()))
    return (
        *kept,
        Diagnostic(
            level=LEVEL,
            code="more_diagnostics",
            message=f"{len(dropped)} further diagnostics left out ({summary})",
            severity=Severity.INFO,
        ),
    )
