"""The root cause of an unreachable goal: back-chaining in the relaxed planning graph.

A goal atom out of delete-relaxed reach names the symptom, ``(contains shot2 cocktail5)``; the
cause is further down: every achiever needs a precondition that is itself out of reach, down to
atoms no action adds from this initial state, ``(clean shot2)``. From each unreachable goal atom
this module follows the achievers (each schema bound by the atom, its other parameters by the
bindings that leave the fewest preconditions out of reach), then picks by a cost fixpoint (as the
additive heuristic does, with "add it to the initial state" as a last action of every atom) a
small set of initial facts, checks with the translator that adding them makes every goal atom
reachable, and drops any the others make unnecessary.
"""

from __future__ import annotations

from collections import Counter, defaultdict, deque
from collections.abc import Iterable, Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import Any

from fast_downward.translate import pddl as fd_pddl

from app.planning.diagnose.common import LEVEL
from app.planning.diagnose.dead_actions import positive_literals
from app.planning.diagnose.reachability import Exploration, explore
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import Atom, ParsedTask

# Bounds that keep a diagnosis instant on large tasks; hitting one only makes the suggestion less
# small (the translator check still says whether it suffices).
_MAX_ATOMS = 400
_BINDINGS_PER_ACHIEVER = 6
_BINDING_NODE_BUDGET = 4_000
_ROUNDS = 3
_MINIMISE_UP_TO = 4

# The price of adding an atom to the initial state, by what kind of atom it is. Atoms no action
# adds are the root causes the back-chaining looks for; a kind the initial state already states
# for other objects is next; a goal atom itself costs a little more than its kind.
_COST_NEVER_ADDED = 1.0
_COST_INITIAL_KIND = 1.25
_COST_OTHER = 3.0
_GOAL_PENALTY = 0.5
_EMPTY_GROUP_BONUS = 0.2
_REPEAT_PENALTY = 0.5
"""An atom naming one object twice where no initial atom of its predicate does, (next l0 l0)."""
"""A member of an invariant group that is empty for its object is a likelier omission."""

_TYPE_PREFIX = "type@"
_FIT_WEIGHT = 0.01
"""Fitting the initial state's pattern only breaks ties between equally good facts."""
_CHAIN_SHOWN = 3
"""Intermediate atoms the message names: the nearest to the goal say the most."""


@dataclass(frozen=True)
class _Option:
    """One way to achieve an atom: a ground action and its preconditions out of reach."""

    action: str
    missing: tuple[Atom, ...]


@dataclass(frozen=True)
class RootCause:
    """What back-chaining found for a task's unreachable goal atoms."""

    goals: tuple[Atom, ...]
    add: tuple[Atom, ...]
    """Initial facts whose addition makes every goal atom relaxed-reachable (when ``sufficient``)."""
    chain: tuple[Atom, ...]
    """The unreachable atoms on the way, from the goals down to the added facts."""
    sufficient: bool

    def predicates(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(a.predicate for a in (*self.chain, *self.add)))


class _Graph:
    """The achievers of unreachable atoms, grounded on demand from the normalised task."""

    def __init__(self, task: ParsedTask, exploration: Exploration,
                 preferred: AbstractSet[Atom]) -> None:
        self.facts = exploration.facts
        self.preferred = preferred
        self.achievers: dict[str, list[tuple[Any, Any]]] = defaultdict(list)
        for action in exploration.fd_task.actions:
            for eff in action.effects:
                if not eff.literal.negated:
                    self.achievers[eff.literal.predicate].append((action, eff))
        self.initial_kinds = frozenset(a.predicate for a in task.problem.init)
        self.repeating_kinds = frozenset(a.predicate for a in task.problem.init
                                         if len(set(a.args)) < len(a.args))
        self.values: dict[tuple[str, int], Counter[str]] = defaultdict(Counter)
        for init_atom in task.problem.init:
            for pos, value in enumerate(init_atom.args):
                self.values[(init_atom.predicate, pos)][value] += 1
        self.goal_atoms = frozenset(
            lit.atom for lit in task.problem.goal or () if not lit.negated)
        self.goal_arg_sets = frozenset(frozenset(a.args) for a in self.goal_atoms)

    def reached(self, predicate: str, args: tuple[str, ...]) -> bool:
        if predicate == "=":
            return len(set(args)) == 1
        return args in self.facts.get(predicate, frozenset())

    def direct_cost(self, atom: Atom) -> float:
        if atom.predicate not in self.achievers:
            cost = _COST_NEVER_ADDED
        else:
            cost = _COST_INITIAL_KIND if atom.predicate in self.initial_kinds else _COST_OTHER
        if atom in self.goal_atoms:
            cost += _GOAL_PENALTY
        if atom in self.preferred:
            cost -= _EMPTY_GROUP_BONUS
        if len(set(atom.args)) < len(atom.args) and atom.predicate not in self.repeating_kinds:
            cost += _REPEAT_PENALTY
        return cost

    def fit(self, atoms: Iterable[Atom], *, as_initial: bool = True) -> float:
        """How well atoms fit the initial state's pattern of their predicate, position by
        position: where each value occurs at most once (a successor relation, one height per
        cell) a value not yet there fills the gap; elsewhere a frequent value is the likelier.
        With ``as_initial`` false only atoms no action adds are judged so (the others are
        needed on the way, not added to the initial state)."""
        total = 0.0
        for atom in atoms:
            # Objects the goal names together belong together (the nut of that hub).
            total += 0.5 * (len(atom.args) > 1 and frozenset(atom.args) in self.goal_arg_sets)
            if not as_initial and atom.predicate in self.achievers:
                continue
            for pos, value in enumerate(atom.args):
                seen = self.values.get((atom.predicate, pos))
                if not seen:
                    continue
                most = max(seen.values())
                if most == 1:
                    # A one-to-one position: a gap fills it, a value already there doubles it.
                    total += 1.0 if seen[value] == 0 else -2.0
                else:
                    total += seen[value] / most
        return total

    def options(self, atom: Atom) -> list[_Option]:
        found: list[_Option] = []
        for action, eff in self.achievers.get(atom.predicate, ()):
            binding = _unify(eff.literal.args, atom.args)
            if binding is None:
                continue
            variables = [*action.parameters, *eff.parameters]
            if isinstance(action.precondition, fd_pddl.ExistentialCondition):
                variables.extend(action.precondition.parameters)
            conditions = [*positive_literals(action.precondition),
                          *positive_literals(eff.condition)]
            types = {str(v.name): str(v.type_name) for v in variables}
            for chosen, missing in self._bindings(conditions, types, binding):
                args = " ".join(chosen.get(str(p.name), "?") for p in action.parameters)
                found.append(_Option(f"({action.name} {args})".replace(" )", ")"), missing))
        return found

    def _bindings(self, conditions: Sequence[Any], types: Mapping[str, str],
                  binding: dict[str, str]) -> list[tuple[dict[str, str], tuple[Atom, ...]]]:
        """The bindings of the free variables that leave the fewest conditions out of reach,
        best first; a binding that breaks a type or an equality is no option."""
        free = [v for v in types if v not in binding]
        domains = {v: sorted(a[0] for a in self.facts.get(_TYPE_PREFIX + types[v], ()))
                   for v in free}
        if any(not domains[v] for v in free):
            return []
        if not all(self.reached(_TYPE_PREFIX + types[v], (value,))
                   for v, value in binding.items() if v in types):
            return []
        # Most constrained first: the variable in the most conditions, then the fewest values.
        free.sort(key=lambda v: (-sum(v in map(str, c.args) for c in conditions), len(domains[v])))
        position = {v: i for i, v in enumerate(free)}
        # Each condition is checked once, when the last of its free variables is bound.
        ready: list[list[Any]] = [[] for _ in range(len(free) + 1)]
        for cond in conditions:
            args = [str(a) for a in cond.args]
            if any(a.startswith("?") and a not in binding and a not in position for a in args):
                return []
            ready[1 + max((position[a] for a in args if a in position), default=-1)].append(cond)
        best: list[tuple[int, float, dict[str, str], tuple[Atom, ...]]] = []
        nodes = 0

        def check(level: int, current: dict[str, str], missing: list[Atom]) -> list[Atom] | None:
            out = list(missing)
            for cond in ready[level]:
                args = tuple(current.get(str(a), str(a)) for a in cond.args)
                if not self.reached(cond.predicate, args):
                    if cond.predicate == "=" or cond.predicate.startswith(_TYPE_PREFIX):
                        return None
                    out.append(Atom(cond.predicate, args))
            return out

        def search(index: int, current: dict[str, str], missing: list[Atom]) -> None:
            nonlocal nodes
            nodes += 1
            if nodes > _BINDING_NODE_BUDGET:
                return
            if len(best) >= _BINDINGS_PER_ACHIEVER and len(missing) > best[-1][0]:
                return
            if index == len(free):
                unique = tuple(dict.fromkeys(missing))
                best.append((len(unique), -self.fit(unique, as_initial=False), dict(current),
                             unique))
                best.sort(key=lambda item: (item[0], item[1]))
                del best[_BINDINGS_PER_ACHIEVER:]
                return
            variable = free[index]
            for value in domains[variable]:
                current[variable] = value
                more = check(index + 1, current, missing)
                if more is not None:
                    search(index + 1, current, more)
                del current[variable]

        start = check(0, binding, [])
        if start is not None:
            search(0, dict(binding), start)
        return [(chosen, missing) for _, _, chosen, missing in best]


def _unify(pattern: Sequence[Any], values: Sequence[str]) -> dict[str, str] | None:
    binding: dict[str, str] = {}
    for arg, value in zip((str(a) for a in pattern), values, strict=True):
        if arg.startswith("?"):
            if binding.setdefault(arg, value) != value:
                return None
        elif arg != value:
            return None
    return binding


def _back_chain(graph: _Graph, goals: Sequence[Atom]) -> tuple[list[Atom], list[Atom]]:
    """Return (facts to add, the unreachable atoms passed on the way) for ``goals``."""
    options: dict[Atom, list[_Option]] = {}
    queue = deque(goals)
    while queue and len(options) < _MAX_ATOMS:
        atom = queue.popleft()
        if atom in options:
            continue
        options[atom] = graph.options(atom)
        for option in options[atom]:
            queue.extend(m for m in option.missing if m not in options)
    closure = _Closure(options)
    wanted = set(goals)
    chosen: list[Atom] = []
    while not wanted <= closure.reached:
        # Greedy set cover: the fact that brings the most unreachable atoms (goal atoms count
        # thrice) within reach per unit of price; ties keep the first found, nearer the goal.
        best: tuple[float, Atom, set[Atom]] | None = None
        for candidate in closure.atoms:
            if candidate in closure.reached:
                continue
            gained = closure.gain(candidate)
            score = ((len(gained) + 2 * len(gained & wanted)) / graph.direct_cost(candidate)
                     + _FIT_WEIGHT * graph.fit((candidate,)))
            if best is None or score > best[0] + 1e-9:
                best = (score, candidate, gained)
        if best is None:
            break
        chosen.append(best[1])
        closure.add(best[1])
    if len(chosen) > 1:
        # Greedy can take two facts where one does both (a nut neither tight nor anywhere).
        fresh = _Closure(options)
        singles = [c for c in fresh.atoms if wanted <= fresh.gain(c)]
        if singles:
            chosen = [min(singles, key=lambda c: (graph.direct_cost(c), -graph.fit((c,))))]
            closure = fresh
            closure.add(chosen[0])
    passed = [a for a in options if a in closure.reached and a not in chosen]
    return chosen, passed


class _Closure:
    """Which atoms of the back-chaining graph the added facts bring within relaxed reach."""

    def __init__(self, options: Mapping[Atom, Sequence[_Option]]) -> None:
        self.targets: list[Atom] = []
        self.uses: dict[Atom, list[int]] = defaultdict(list)
        counts: list[int] = []
        for atom, choices in options.items():
            for option in choices:
                index = len(self.targets)
                self.targets.append(atom)
                counts.append(len(option.missing))
                for needed in option.missing:
                    self.uses[needed].append(index)
        self.atoms = list(dict.fromkeys([*options, *self.uses]))
        self.counts = counts
        self.reached: set[Atom] = set()

    def _spread(self, start: Atom, counts: list[int], reached: set[Atom]) -> set[Atom]:
        gained = {start}
        reached.add(start)
        stack = [start]
        while stack:
            for index in self.uses.get(stack.pop(), ()):
                counts[index] -= 1
                target = self.targets[index]
                if counts[index] == 0 and target not in reached:
                    reached.add(target)
                    gained.add(target)
                    stack.append(target)
        return gained

    def gain(self, atom: Atom) -> set[Atom]:
        return self._spread(atom, list(self.counts), set(self.reached))

    def add(self, atom: Atom) -> None:
        self._spread(atom, self.counts, self.reached)


def _unreachable_goal_atoms(task: ParsedTask, exploration: Exploration) -> list[Atom]:
    return [lit.atom for lit in task.problem.goal or ()
            if not lit.negated and lit.atom.predicate != "="
            and lit.atom.args not in exploration.facts.get(lit.atom.predicate, frozenset())]


def find_root_cause(task: ParsedTask, exploration: Exploration,
                    preferred: AbstractSet[Atom] = frozenset()) -> RootCause | None:
    """Back-chain from the goal atoms out of relaxed reach; None when there are none (or the
    goal is not a conjunction of literals). ``preferred`` atoms (the members of invariant groups
    empty for their object) are likelier omissions."""
    goals = _unreachable_goal_atoms(task, exploration)
    if not goals:
        return None
    add: list[Atom] = []
    chain: list[Atom] = []
    current, left = exploration, goals
    for _ in range(_ROUNDS):
        more, passed = _back_chain(_Graph(task, current, preferred), left)
        add.extend(a for a in more if a not in add)
        chain.extend(a for a in passed if a not in chain)
        current = explore(task, add)
        left = _unreachable_goal_atoms(task, current)
        if not left:
            break
    sufficient = current.goal_reachable
    if sufficient and 1 < len(add) <= _MINIMISE_UP_TO:
        for atom in list(add):
            trial = [a for a in add if a != atom]
            if explore(task, trial).goal_reachable:
                add = trial
    return RootCause(tuple(goals), tuple(add), tuple(chain), sufficient)


def missing_initial_facts(task: ParsedTask, exploration: Exploration, limit: int,
                          preferred: AbstractSet[Atom] = frozenset()) -> list[Diagnostic]:
    """The ``missing_initial_facts`` diagnostic: what to add so the goal comes within reach."""
    cause = find_root_cause(task, exploration, preferred)
    if cause is None or not cause.add:
        return []
    facts = [str(a) for a in cause.add]
    shown = ", ".join(facts[:limit]) + (f" (and {len(facts) - limit} more)"
                                        if len(facts) > limit else "")
    goals = ", ".join(str(a) for a in cause.goals[:3])
    steps = [str(a) for a in cause.chain if a not in cause.goals][:_CHAIN_SHOWN]
    via = f"passes through {', '.join(steps)} and " if steps else ""
    verdict = ("adding them to the initial state makes every goal atom reachable "
               "(ignoring delete effects)" if cause.sufficient
               else "adding them is not enough on its own")
    message = (f"goal atom(s) {goals} cannot be reached: every way to them {via}"
               f"needs facts that nothing makes true from this initial state: {shown}; {verdict}; "
               f"predicates involved: {', '.join(cause.predicates())}. "
               f"Suggestion: add {shown} if the task says so")
    return [Diagnostic(level=LEVEL, code="missing_initial_facts", message=message,
                       severity=Severity.ERROR, subject=tuple(facts[:limit]),
                       suggest=tuple(facts[:limit]))]
