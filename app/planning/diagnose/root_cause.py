"""The root cause of an unreachable goal: back-chaining in the relaxed planning graph.

A goal atom out of delete-relaxed reach names the symptom, ``(contains shot2 cocktail5)``; the
cause is further down: every achiever needs a precondition that is itself out of reach, down to
atoms no action adds from this initial state, ``(clean shot2)``. From each unreachable goal atom
this module follows the achievers (``achievers.AchieverGraph``), picks by greedy set cover over
that graph a small set of initial facts that brings every goal atom within reach, checks with the
translator that it does, and drops any the others make unnecessary.
"""

from __future__ import annotations

from collections import defaultdict, deque
from collections.abc import Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass

from app.planning.diagnose.achievers import AchieverGraph, Option
from app.planning.diagnose.common import LEVEL
from app.planning.diagnose.reachability import Exploration, explore
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import Atom, ParsedTask

# Bounds that keep a diagnosis instant on large tasks; hitting one only makes the suggestion less
# small (the translator check still says whether it suffices).
_MAX_ATOMS = 400
_ROUNDS = 3
_MINIMISE_UP_TO = 4

_FIT_WEIGHT = 0.01
"""Fitting the initial state's pattern only breaks ties between equally good facts."""
_CHAIN_SHOWN = 3
"""Intermediate atoms the message names: the nearest to the goal say the most."""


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


def _back_chain(graph: AchieverGraph, goals: Sequence[Atom]) -> tuple[list[Atom], list[Atom]]:
    """Return (facts to add, the unreachable atoms passed on the way) for ``goals``."""
    options: dict[Atom, list[Option]] = {}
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

    def __init__(self, options: Mapping[Atom, Sequence[Option]]) -> None:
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
        more, passed = _back_chain(AchieverGraph(task, current, preferred), left)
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
