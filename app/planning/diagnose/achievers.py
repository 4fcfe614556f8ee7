"""The achievers of delete-relaxed unreachable atoms, grounded on demand for back-chaining.

Each achiever schema is bound by the atom it would add; its other parameters by the bindings that
leave the fewest preconditions out of reach (and, among those, fit the initial state best). Also
the price of adding an atom to the initial state instead, by what kind of atom it is.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass
from typing import Any

from fast_downward.translate import pddl as fd_pddl

from app.planning.diagnose.dead_actions import positive_literals
from app.planning.diagnose.reachability import Exploration
from app.planning.model.pddl import Atom, ParsedTask

# Bounds that keep a diagnosis instant on large tasks; hitting one only makes the suggestion less
# small (the translator check still says whether it suffices).
_BINDINGS_PER_ACHIEVER = 6
_BINDING_NODE_BUDGET = 4_000

# The price of adding an atom to the initial state, by what kind of atom it is. Atoms no action
# adds are the root causes the back-chaining looks for; a kind the initial state already states
# for other objects is next; a goal atom itself costs a little more than its kind.
_COST_NEVER_ADDED = 1.0
_COST_INITIAL_KIND = 1.25
_COST_OTHER = 3.0
_GOAL_PENALTY = 0.5
_EMPTY_GROUP_BONUS = 0.2
"""A member of an invariant group that is empty for its object is a likelier omission."""
_REPEAT_PENALTY = 0.5
"""An atom naming one object twice where no initial atom of its predicate does, (next l0 l0)."""

_TYPE_PREFIX = "type@"


@dataclass(frozen=True)
class Option:
    """One way to achieve an atom: a ground action and its preconditions out of reach."""

    action: str
    missing: tuple[Atom, ...]


class AchieverGraph:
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

    def options(self, atom: Atom) -> list[Option]:
        found: list[Option] = []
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
                found.append(Option(f"({action.name} {args})".replace(" )", ")"), missing))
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
