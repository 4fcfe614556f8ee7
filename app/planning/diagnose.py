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

import contextlib
import copy
import io
import itertools
import threading
import time
from collections import Counter, defaultdict, deque
from collections.abc import Iterable, Iterator, Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import Any

from fast_downward.translate import build_model, invariant_finder, normalize, pddl_to_prolog
from fast_downward.translate import invariants as fd_invariants
from fast_downward.translate import pddl as fd_pddl

from app.planning.diagnostics import Diagnostic, Severity
from app.planning.pddl import Atom, Literal, ParsedTask

LEVEL = 3

MAX_DIAGNOSTICS = 12
"""A repair prompt stays readable with about a dozen findings; the rest are summarised."""

# Invariant synthesis is a search over candidate invariants; on the benchmark domains it ends in
# milliseconds, but a large or odd domain must not stall a diagnosis that should be instant.
_INVARIANT_TIME_S = 0.5
_INVARIANT_MAX_CANDIDATES = 20_000

# The precondition join is a backtracking search; a node budget bounds pathological schemas
# (an unknown answer only makes an explanation less minimal, never wrong).
_JOIN_NODE_BUDGET = 20_000

_ANY = "?any"
"""How the counted (free) argument of a group is written: ``(on ?o ?any)``."""

# The translator keeps module-level state (option globals, name counters) and prints progress
# to stdout; one pass at a time keeps both sane when callers use worker threads.
_TRANSLATOR_LOCK = threading.Lock()

_TYPE_PREFIX = "type@"


# --- the translator pass ----------------------------------------------------------------------


@dataclass(frozen=True)
class _Exploration:
    """What one delete-relaxed exploration of a (normalised copy of a) task yields."""

    fd_task: Any
    """The normalised copy; its actions are the keys of ``action_params``."""
    facts: Mapping[str, frozenset[tuple[str, ...]]]
    """Every relaxed-reachable atom by predicate, including ``=`` and ``type@T`` atoms."""
    action_params: Mapping[Any, tuple[tuple[str, ...], ...]]
    """Reachable parameter tuples of each normalised action (possibly none)."""
    goal_reachable: bool


def _explore(task: ParsedTask) -> _Exploration:
    fd_task = _fresh_copy(task)
    with _TRANSLATOR_LOCK, contextlib.redirect_stdout(io.StringIO()):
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
    return _Exploration(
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
    exploration = _explore(task)
    return _domain_atoms(task, exploration)


def _domain_atoms(task: ParsedTask, exploration: _Exploration) -> frozenset[Atom]:
    predicates = task.domain.predicates
    return frozenset(
        Atom(predicate, args)
        for predicate, tuples in exploration.facts.items()
        if predicate in predicates
        for args in tuples
    )


# --- invariants --------------------------------------------------------------------------------


def _find_invariants(exploration: _Exploration) -> tuple[Any, ...]:
    """Synthesise the domain's "count never increases" invariants, within a time budget.

    Each returned candidate has passed the translator's balance check in full; stopping early
    only means fewer invariants.
    """
    reachable_params: defaultdict[Any, list[tuple[str, ...]]] = defaultdict(list)
    for action, tuples in exploration.action_params.items():
        reachable_params[action].extend(tuples)
    fd_task = exploration.fd_task
    found: list[Any] = []
    with _TRANSLATOR_LOCK, contextlib.redirect_stdout(io.StringIO()):
        candidates = deque(
            itertools.islice(
                invariant_finder.get_initial_invariants(fd_task), _INVARIANT_MAX_CANDIDATES
            )
        )
        seen = set(candidates)
        checker = invariant_finder.BalanceChecker(fd_task, reachable_params)

        def enqueue(candidate: Any) -> None:
            if len(seen) < _INVARIANT_MAX_CANDIDATES and candidate not in seen:
                seen.add(candidate)
                candidates.append(candidate)

        deadline = time.perf_counter() + _INVARIANT_TIME_S
        while candidates and time.perf_counter() < deadline:
            candidate = candidates.popleft()
            if candidate.check_balance(checker, enqueue):
                found.append(candidate)
    return tuple(sorted(found, key=str))


@dataclass(frozen=True)
class _Group:
    """One synthesised invariant and how many of its atoms hold initially, per instance."""

    invariant: Any
    counts: Mapping[tuple[str, ...], int]
    """Instance parameters → number of true initial atoms (instances with none are absent)."""

    @property
    def arity(self) -> int:
        return int(self.invariant.arity())

    def parts(self) -> list[Any]:
        return sorted(self.invariant.parts)

    def predicates(self) -> frozenset[str]:
        return frozenset(part.predicate for part in self.invariant.parts)

    def matches(self, atom: Atom, params: tuple[str, ...]) -> bool:
        part = self.invariant.predicate_to_part.get(atom.predicate)
        if part is None:
            return False
        return all(
            atom.args[pos] == params[arg]
            for pos, arg in enumerate(part.args)
            if arg != fd_invariants.COUNTED
        )

    def schematic(self, params: Sequence[str]) -> tuple[str, ...]:
        """Write the group's atoms for one instance, the free argument as ``?any``."""
        return tuple(
            "("
            + " ".join(
                (
                    part.predicate,
                    *(_ANY if arg == fd_invariants.COUNTED else params[arg] for arg in part.args),
                )
            )
            + ")"
            for part in self.parts()
        )


def _groups(task: ParsedTask, exploration: _Exploration) -> tuple[_Group, ...]:
    groups: list[_Group] = []
    for invariant in _find_invariants(exploration):
        counts: Counter[tuple[str, ...]] = Counter()
        for atom in task.problem.init:
            if atom.predicate in invariant.predicates:
                values = invariant.get_parameters(fd_pddl.Atom(atom.predicate, atom.args))
                counts[tuple(values[i] for i in range(invariant.arity()))] += 1
        groups.append(_Group(invariant, dict(counts)))
    return tuple(groups)


def invariant_groups(task: ParsedTask) -> tuple[tuple[str, ...], ...]:
    """Return the ground mutex groups: sets of reachable atoms of which at most one ever holds.

    Like the translator, only instances with exactly one true initial atom count as groups; each
    lists its relaxed-reachable atoms. Singletons are left out.
    """
    exploration = _explore(task)
    reachable = _domain_atoms(task, exploration)
    by_predicate: dict[str, list[Atom]] = defaultdict(list)
    for atom in reachable:
        by_predicate[atom.predicate].append(atom)
    result: set[tuple[str, ...]] = set()
    for group in _groups(task, exploration):
        for params, count in group.counts.items():
            if count != 1:
                continue
            members = sorted(
                str(atom)
                for predicate in group.predicates()
                for atom in by_predicate.get(predicate, ())
                if group.matches(atom, params)
            )
            if len(members) > 1:
                result.add(tuple(members))
    return tuple(sorted(result))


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
    found.extend(_undeclared_types(task, limit))
    found.extend(_type_mismatches(task, limit))
    found.extend(_goal_shape(task, limit))
    try:
        exploration = _explore(task)
    except (Exception, SystemExit) as exc:  # the translator exits on some malformed inputs
        found.append(_analysis_failed("reachability", exc))
        found.extend(_objects_without_state(task, limit))
        return _cap(found)
    reachable = _domain_atoms(task, exploration)
    goal_found = _unreachable_goal(task, exploration, reachable, limit)
    try:
        groups = _groups(task, exploration)
    except (Exception, SystemExit) as exc:
        groups = ()
        found.append(_analysis_failed("invariant", exc))
    invariant_found = _invariant_violations(task, exploration, groups, limit)
    found.extend(goal_found)
    found.extend(invariant_found)
    found.extend(_objects_without_state(task, limit))
    found.extend(_never_applicable(task, exploration, limit))
    if (
        not goal_found
        and task.problem.goal != ()
        and not _goal_already_true(task)
        and not any(d.severity is Severity.ERROR for d in invariant_found)
    ):
        found.append(_goal_relaxed_reachable())
    return _cap(found)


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


def _listed(items: Sequence[str], limit: int) -> tuple[tuple[str, ...], str]:
    """Cap a subject list; the suffix says how many were left out."""
    shown = tuple(items[:limit])
    left = len(items) - len(shown)
    return shown, (f" (and {left} more)" if left else "")


def _diag(
    code: str, message: str, subject: Sequence[str], limit: int, severity: Severity
) -> Diagnostic:
    shown, more = _listed(subject, limit)
    return Diagnostic(
        level=LEVEL, code=code, message=message + more, severity=severity, subject=shown
    )


# --- bookkeeping checks -----------------------------------------------------------------------


def _undeclared_types(task: ParsedTask, limit: int) -> list[Diagnostic]:
    declared = task.domain.types
    bad = sorted(
        f"{name} - {kind}" for name, kind in task.problem.objects.items() if kind not in declared
    )
    if not bad:
        return []
    return [
        _diag(
            "undeclared",
            f"{len(bad)} object(s) have a type the domain does not declare: "
            + ", ".join(bad[:limit]),
            [b.split(" - ", 1)[0] for b in bad],
            limit,
            Severity.ERROR,
        )
    ]


def _object_types(task: ParsedTask) -> dict[str, str]:
    return {**task.domain.constants, **task.problem.objects}


def _type_mismatches(task: ParsedTask, limit: int) -> list[Diagnostic]:
    types = _object_types(task)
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
        _diag(
            "type_mismatch",
            f"{len(bad)} fact(s) give a predicate an argument of the wrong type; "
            "no action can use them",
            bad,
            limit,
            Severity.ERROR,
        )
    ]


def _holds(lit: Literal, state: AbstractSet[Atom]) -> bool:
    """Tell whether a literal holds in a state (equality holds between equal names only)."""
    equality = lit.atom.predicate == "="
    true = len(set(lit.atom.args)) == 1 if equality else lit.atom in state
    return true != lit.negated


def _goal_already_true(task: ParsedTask) -> bool:
    goal = task.problem.goal
    init = set(task.problem.init)
    return bool(goal) and all(_holds(lit, init) for lit in goal or ())


def _goal_shape(task: ParsedTask, limit: int) -> list[Diagnostic]:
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
    if _goal_already_true(task):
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


def _objects_without_state(task: ParsedTask, limit: int) -> list[Diagnostic]:
    mentioned = {arg for atom in task.problem.init for arg in atom.args}
    in_goal = {arg for lit in task.problem.goal or () for arg in lit.atom.args}
    missing = [name for name in task.problem.objects if name not in mentioned]
    if not missing:
        return []
    # Goal objects first: a goal about an object nothing is known of is the likelier mistake.
    ordered = sorted(missing, key=lambda name: (name not in in_goal, name))
    goal_count = sum(1 for name in missing if name in in_goal)
    note = f", {goal_count} of them named in the goal" if goal_count else ""
    return [
        _diag(
            "object_without_state",
            f"{len(missing)} object(s) appear in no initial fact{note}; "
            "their position or state was probably left out",
            ordered,
            limit,
            Severity.WARNING,
        )
    ]


# --- goal reachability ---------------------------------------------------------------------------


def _deleted_predicates(fd_task: Any) -> frozenset[str]:
    return frozenset(
        eff.literal.predicate
        for action in fd_task.actions
        for eff in action.effects
        if eff.literal.negated
    )


def _added_predicates(fd_task: Any) -> frozenset[str]:
    return frozenset(
        eff.literal.predicate
        for action in fd_task.actions
        for eff in action.effects
        if not eff.literal.negated
    )


def _unreachable_goal(
    task: ParsedTask, exploration: _Exploration, reachable: frozenset[Atom], limit: int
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
            _diag(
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
        _diag(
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
        return _holds(lit, init)
    if lit.negated:
        return lit.atom not in init or lit.atom.predicate in deleted
    return lit.atom in reachable


def _condition_atoms(condition: Any) -> Iterator[Atom]:
    """Yield the atoms a translator condition mentions (equality left out)."""
    if isinstance(condition, fd_pddl.Literal) and condition.predicate != "=":
        yield Atom(condition.predicate, tuple(str(a) for a in condition.args))
    for part in getattr(condition, "parts", ()):
        yield from _condition_atoms(part)


def _goal_relaxed_reachable() -> Diagnostic:
    return Diagnostic(
        level=LEVEL,
        code="goal_relaxed_reachable",
        message="every goal atom is reachable when delete effects are ignored and no domain "
        "invariant is broken: the goal may be blocked by the order of actions (an object used "
        "up or a state that cannot be undone), a contradictory initial state, or the planner "
        "ran out of time",
        severity=Severity.INFO,
    )


# --- invariant violations --------------------------------------------------------------------


def _effect_predicates(task: ParsedTask) -> frozenset[str]:
    return frozenset(
        eff.literal.predicate for action in task.fd_task.actions for eff in action.effects
    )


def _precondition_predicates(fd_task: Any) -> frozenset[str]:
    return frozenset(
        lit.predicate
        for action in fd_task.actions
        for lit in _positive_literals(action.precondition)
    )


def _invariant_violations(
    task: ParsedTask, exploration: _Exploration, groups: Sequence[_Group], limit: int
) -> list[Diagnostic]:
    found: list[Diagnostic] = []
    added = _added_predicates(exploration.fd_task)
    needed = _precondition_predicates(exploration.fd_task)
    goal_atoms = [lit.atom for lit in task.problem.goal or () if not lit.negated]
    static = frozenset(task.domain.predicates) - _effect_predicates(task)
    objects = sorted(_object_types(task))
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
                _diag(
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
    group: _Group,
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
    types = _object_types(task)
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


def _roles(group: _Group, position: int, fd_task: Any, static: frozenset[str]) -> frozenset[str]:
    """Return the static unary predicates every action adding a group atom requires of the
    object at parameter ``position`` (``(item_loadable ?c)`` before something is put in ?c)."""
    result: set[str] | None = None
    for action in fd_task.actions:
        conditions = _positive_literals(action.precondition)
        for eff in action.effects:
            part = group.invariant.predicate_to_part.get(eff.literal.predicate)
            if part is None or eff.literal.negated:
                continue
            variables = {
                str(eff.literal.args[pos]) for pos, arg in enumerate(part.args) if arg == position
            }
            required = {
                lit.predicate
                for lit in (*conditions, *_positive_literals(eff.condition))
                if lit.predicate in static and len(lit.args) == 1 and str(lit.args[0]) in variables
            }
            result = required if result is None else result & required
    return frozenset(result or ())


def _allowed_types(task: ParsedTask, group: _Group, position: int) -> list[tuple[str, ...]] | None:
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
    group: _Group, goal_atoms: Sequence[Atom], needed: frozenset[str], limit: int
) -> Diagnostic:
    atoms = group.schematic(())
    blocked = [a for a in goal_atoms if group.matches(a, ())]
    required = bool(blocked) or bool(group.predicates() & needed)
    return _diag(
        "invariant_violation",
        f"none of {', '.join(atoms)} holds in the initial state, and no action can make one "
        f"true from none; {_consequence(blocked, required, '')}",
        atoms,
        limit,
        Severity.ERROR if blocked else Severity.WARNING,
    )


def _stateless_objects(
    group: _Group,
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
    return _diag(
        "invariant_violation",
        f"{len(orphans)} object(s) have no state: for them{role} none of {pattern} holds "
        f"initially ({peers}), and no action can make one "
        f"true; {_consequence(blocked, required, ' with them')}",
        orphans,
        limit,
        Severity.ERROR if blocked else Severity.WARNING,
    )


def _mentions_at(group: _Group, atom: Atom, position: int, names: set[str]) -> bool:
    """Tell whether ``atom`` is in the group with one of ``names`` as parameter ``position``."""
    part = group.invariant.predicate_to_part.get(atom.predicate)
    if part is None:
        return False
    return any(arg == position and atom.args[pos] in names for pos, arg in enumerate(part.args))


def _crowded_atoms(task: ParsedTask, group: _Group) -> list[str]:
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


# --- actions that never fire -------------------------------------------------------------------


def _positive_literals(condition: Any) -> list[Any]:
    """The positive literals of a normalised precondition (a conjunction of literals)."""
    if isinstance(condition, fd_pddl.ExistentialCondition):
        condition = condition.parts[0]
    parts = condition.parts if isinstance(condition, fd_pddl.Conjunction) else (condition,)
    return [p for p in parts if isinstance(p, fd_pddl.Literal) and not p.negated]


def _never_applicable(task: ParsedTask, exploration: _Exploration, limit: int) -> list[Diagnostic]:
    variants: dict[str, list[Any]] = defaultdict(list)
    fired: set[str] = set()
    for action, params in exploration.action_params.items():
        variants[action.name].append(action)
        if params:
            fired.add(action.name)
    found: list[Diagnostic] = []
    index = _FactIndex(exploration.facts)
    for name in task.domain.actions:
        if name in fired or name not in variants:
            continue
        blockers: list[str] = []
        together = False
        for action in variants[name]:
            atoms, jointly = _blockers(action, index)
            together = together or jointly
            blockers.extend(b for b in atoms if b not in blockers)
        parameters = " ".join(f"{p.name} - {p.type_name}" for p in variants[name][0].parameters)
        if blockers:
            never = (
                "these preconditions never hold together for the same objects"
                if together
                else "these preconditions are never true for any objects"
            )
            message = (
                f"action {name} ({parameters}) can never run, even ignoring delete effects: "
                + never
            )
        else:
            message = (
                f"action {name} ({parameters}) can never run; its preconditions hold, so its "
                "cost or a quantified condition has no initial value"
            )
        # An action that never fires is a symptom, not proof: many solvable problems have one.
        found.append(_diag("action_never_applicable", message, blockers, limit, Severity.WARNING))
    return found


class _FactIndex:
    """Relaxed-reachable facts by predicate, indexed by (position, value) for the join."""

    def __init__(self, facts: Mapping[str, frozenset[tuple[str, ...]]]) -> None:
        self._all: dict[str, list[tuple[str, ...]]] = {p: sorted(v) for p, v in facts.items()}
        self._by_arg: dict[tuple[str, int, str], list[tuple[str, ...]]] = defaultdict(list)
        for predicate, tuples in self._all.items():
            for fact in tuples:
                for pos, value in enumerate(fact):
                    self._by_arg[(predicate, pos, value)].append(fact)

    def matching(self, predicate: str, pattern: Sequence[str | None]) -> list[tuple[str, ...]]:
        """Return the facts of ``predicate`` that agree with every bound (non-None) argument."""
        candidates = self._all.get(predicate, [])
        for pos, want in enumerate(pattern):
            if want is not None:
                narrowed = self._by_arg.get((predicate, pos, want), [])
                if len(narrowed) < len(candidates):
                    candidates = narrowed
        return [
            fact
            for fact in candidates
            if len(fact) == len(pattern)
            and all(want is None or want == got for want, got in zip(pattern, fact, strict=True))
        ]


class _BudgetExceeded(Exception):
    """The join search ran past its node budget: satisfiability unknown."""


def _conjunction(action: Any) -> list[Any]:
    """The atoms an action instance needs: its parameters' types, then its positive literals."""
    params = list(action.parameters)
    if isinstance(action.precondition, fd_pddl.ExistentialCondition):
        params.extend(action.precondition.parameters)
    atoms: list[Any] = [p.get_atom() for p in params]
    atoms.extend(_positive_literals(action.precondition))
    if isinstance(action.precondition, fd_pddl.Falsity):
        atoms.append(fd_pddl.Atom("@always-false", []))
    return atoms


def _blockers(action: Any, index: _FactIndex) -> tuple[list[str], bool]:
    """Return preconditions of an unreachable action that cannot hold, and whether only together.

    Atoms with no reachable instance at all are each reported; otherwise a minimal
    unsatisfiable subset is found by deletion (drop an atom whenever the rest still cannot be
    satisfied), type atoms tried first so that they stay only where they matter.
    """
    atoms = _conjunction(action)
    alone = [a for a in atoms if _satisfiable([a], index) is False]
    if alone:
        return [_render(a) for a in alone], False
    if _satisfiable(atoms, index) is not False:
        return [], False
    core = sorted(atoms, key=lambda a: not str(a.predicate).startswith(_TYPE_PREFIX))
    i = 0
    while i < len(core):
        trial = core[:i] + core[i + 1 :]
        if _satisfiable(trial, index) is False:
            core = trial
        else:
            i += 1
    return [_render(a) for a in core], True


def _render(atom: Any) -> str:
    predicate = str(atom.predicate)
    if predicate.startswith(_TYPE_PREFIX):
        return f"({atom.args[0]} - {predicate[len(_TYPE_PREFIX) :]})"
    return "(" + " ".join((predicate, *(str(a) for a in atom.args))) + ")"


def _satisfiable(atoms: Sequence[Any], index: _FactIndex) -> bool | None:
    """Tell whether some binding of the variables makes every atom reachable (None: unknown)."""
    binding: dict[str, str] = {}
    nodes = 0

    def pattern(atom: Any) -> list[str | None]:
        return [
            binding.get(arg) if arg.startswith("?") else arg for arg in (str(a) for a in atom.args)
        ]

    def search(remaining: list[Any]) -> bool:
        nonlocal nodes
        if not remaining:
            return True
        nodes += 1
        if nodes > _JOIN_NODE_BUDGET:
            raise _BudgetExceeded
        # First fail: the atom with the fewest matches under the current binding.
        best: tuple[int, list[tuple[str, ...]]] | None = None
        for i, atom in enumerate(remaining):
            matches = index.matching(str(atom.predicate), pattern(atom))
            if not matches:
                return False
            if best is None or len(matches) < len(best[1]):
                best = (i, matches)
        assert best is not None
        chosen, matches = best
        atom = remaining[chosen]
        rest = remaining[:chosen] + remaining[chosen + 1 :]
        for fact in matches:
            bound: list[str] = []
            consistent = True
            for arg, value in zip((str(a) for a in atom.args), fact, strict=True):
                if not arg.startswith("?"):
                    continue
                current = binding.get(arg)
                if current is None:
                    binding[arg] = value
                    bound.append(arg)
                elif current != value:
                    consistent = False
                    break
            if consistent and search(rest):
                return True
            for arg in bound:
                del binding[arg]
        return False

    try:
        return search(list(atoms))
    except _BudgetExceeded:
        return None
