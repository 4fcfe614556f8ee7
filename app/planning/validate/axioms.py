"""Derived predicates (``:derived``) as PDDL 2.2 defines them: each state's derived atoms are the
least fixpoint of the axioms over its basic atoms, stratum by stratum.

A derived predicate that an axiom's body uses negated must be complete before that axiom is
evaluated, so the predicates are ordered in strata (a negated dependency goes to a lower stratum,
a positive one to the same or a lower one); a domain with no such order has no PDDL 2.2 meaning
and is refused. Within a stratum every body is monotone in the stratum's own predicates, so
adding every head whose body holds until nothing is added reaches the least fixpoint.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from fast_downward.translate import pddl as fd

from app.planning.model.errors import PlanningError
from app.planning.validate.conditions import (
    Condition,
    Fact,
    State,
    World,
    compile_condition,
)


class UnstratifiedAxiomsError(PlanningError):
    """The derived predicates depend negatively on themselves, through a cycle: PDDL 2.2 gives
    such axioms no meaning, so no plan of the domain can be validated."""

    code = "unstratified_axioms"


@dataclass(frozen=True)
class _Axiom:
    """One ``(:derived (head ?x ...) body)``: the head holds wherever the body does."""

    predicate: str
    variables: tuple[str, ...]
    """The head's variables, then any the translator added (bound as ``exists`` would)."""
    arity: int
    domains: tuple[tuple[str, ...], ...]
    body: Condition

    def heads(self, state: State) -> Iterator[Fact]:
        """Yield the head atoms whose body holds in ``state`` and that ``state`` lacks."""
        for values in itertools.product(*self.domains):
            head = (self.predicate, *values[: self.arity])
            if head not in state and self.body.holds(state, dict(zip(self.variables, values,
                                                                    strict=True))):
                yield head


@dataclass(frozen=True)
class Axioms:
    """A domain's axioms, in strata; ``closure`` gives a state its derived atoms."""

    derived: frozenset[str]
    strata: tuple[tuple[_Axiom, ...], ...]

    def closure(self, state: State) -> State:
        """Return ``state``'s basic atoms with the derived atoms they imply (any derived atom
        ``state`` holds is recomputed, never kept)."""
        if not self.strata:
            return state
        current = frozenset(f for f in state if f[0] not in self.derived)
        for stratum in self.strata:
            while True:
                added = {head for axiom in stratum for head in axiom.heads(current)}
                if not added:
                    break
                current = current | added
        return current


NO_AXIOMS = Axioms(frozenset(), ())


def _literals(condition: Any) -> Iterator[Any]:
    """Every literal of a translator condition (in negation normal form, so each literal's own
    sign is its polarity)."""
    stack = [condition]
    while stack:
        part = stack.pop()
        if isinstance(part, fd.Literal):
            yield part
        else:
            stack.extend(getattr(part, "parts", ()))


def _strata(dependencies: Mapping[str, Iterable[tuple[str, bool]]]) -> dict[str, int]:
    """Each derived predicate's stratum: at least that of a positive dependency, above that of a
    negated one. Raises ``UnstratifiedAxiomsError`` where no such numbering exists."""
    level = dict.fromkeys(dependencies, 0)
    # A numbering exists iff this settles within one raise per predicate (no negative cycle).
    for _round in range(len(level) + 1):
        changed = False
        for head, uses in dependencies.items():
            for used, negated in uses:
                need = level[used] + (1 if negated else 0)
                if level[head] < need:
                    level[head] = need
                    changed = True
        if not changed:
            return level
    cyclic = sorted(p for p, n in level.items() if n >= len(level))
    raise UnstratifiedAxiomsError(
        f"the derived predicates {', '.join(cyclic) or ', '.join(sorted(level))} depend on "
        "their own negation through their axioms, which PDDL 2.2 does not allow (the axioms "
        "must be stratified): no plan of this domain can be validated")


def compile_axioms(axioms: Iterable[Any], world: World) -> Axioms:
    """Compile the translator's axioms against the task's objects. Raises
    ``UnstratifiedAxiomsError``."""
    parsed = list(axioms)
    if not parsed:
        return NO_AXIOMS
    derived = frozenset(str(a.name) for a in parsed)
    dependencies: dict[str, set[tuple[str, bool]]] = {name: set() for name in derived}
    for axiom in parsed:
        for literal in _literals(axiom.condition):
            if literal.predicate in derived:
                dependencies[str(axiom.name)].add((str(literal.predicate),
                                                   bool(literal.negated)))
    level = _strata(dependencies)
    compiled = [
        _Axiom(
            predicate=str(axiom.name),
            variables=tuple(str(p.name) for p in axiom.parameters),
            arity=int(axiom.num_external_parameters),
            domains=tuple(world.objects_of(p.type_name) for p in axiom.parameters),
            body=compile_condition(axiom.condition, world),
        )
        for axiom in parsed
    ]
    strata = tuple(
        tuple(a for a in compiled if level[a.predicate] == n)
        for n in sorted(set(level.values()))
    )
    return Axioms(derived, strata)
