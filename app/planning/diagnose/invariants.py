"""Domain invariants: the translator's invariant synthesis and the ground mutex groups."""

from __future__ import annotations

import contextlib
import io
import itertools
import time
from collections import Counter, defaultdict, deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from fast_downward.translate import invariant_finder
from fast_downward.translate import invariants as fd_invariants
from fast_downward.translate import pddl as fd_pddl

from app.planning.diagnose.reachability import TRANSLATOR_LOCK, Exploration, domain_atoms, explore
from app.planning.model.pddl import Atom, ParsedTask

# Invariant synthesis is a search over candidate invariants; on the benchmark domains it ends in
# milliseconds, but a large or odd domain must not stall a diagnosis that should be instant.
_INVARIANT_TIME_S = 0.5
_INVARIANT_MAX_CANDIDATES = 20_000


_ANY = "?any"
"""How the counted (free) argument of a group is written: ``(on ?o ?any)``."""


# --- invariants --------------------------------------------------------------------------------


def _find_invariants(exploration: Exploration) -> tuple[Any, ...]:
    """Synthesise the domain's "count never increases" invariants, within a time budget.

    Each returned candidate has passed the translator's balance check in full; stopping early
    only means fewer invariants.
    """
    reachable_params: defaultdict[Any, list[tuple[str, ...]]] = defaultdict(list)
    for action, tuples in exploration.action_params.items():
        reachable_params[action].extend(tuples)
    fd_task = exploration.fd_task
    found: list[Any] = []
    with TRANSLATOR_LOCK, contextlib.redirect_stdout(io.StringIO()):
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
class InvariantGroup:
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


def find_groups(task: ParsedTask, exploration: Exploration) -> tuple[InvariantGroup, ...]:
    groups: list[InvariantGroup] = []
    for invariant in _find_invariants(exploration):
        counts: Counter[tuple[str, ...]] = Counter()
        for atom in task.problem.init:
            if atom.predicate in invariant.predicates:
                values = invariant.get_parameters(fd_pddl.Atom(atom.predicate, atom.args))
                counts[tuple(values[i] for i in range(invariant.arity()))] += 1
        groups.append(InvariantGroup(invariant, dict(counts)))
    return tuple(groups)


def invariant_groups(task: ParsedTask) -> tuple[tuple[str, ...], ...]:
    """Return the ground mutex groups: sets of reachable atoms of which at most one ever holds.

    Like the translator, only instances with exactly one true initial atom count as groups; each
    lists its relaxed-reachable atoms. Singletons are left out.
    """
    exploration = explore(task)
    reachable = domain_atoms(task, exploration)
    by_predicate: dict[str, list[Atom]] = defaultdict(list)
    for atom in reachable:
        by_predicate[atom.predicate].append(atom)
    result: set[tuple[str, ...]] = set()
    for group in find_groups(task, exploration):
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
