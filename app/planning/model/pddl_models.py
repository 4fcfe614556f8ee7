"""The frozen models of PDDL the service works with (``pddl`` builds them from the translator's
parse): a domain's types, constants and signatures, a problem's objects, init and goal."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

ArgTypes = tuple[str, ...]
"""The types an argument may take: one type, or the members of an ``(either ...)``."""


@dataclass(frozen=True)
class PredicateSig:
    name: str
    arg_types: tuple[ArgTypes, ...]
    arg_names: tuple[str, ...] = ()
    """The parameter names the PDDL declares (``?from``), where it was parsed from text."""

    @property
    def arity(self) -> int:
        return len(self.arg_types)


@dataclass(frozen=True)
class CostUse:
    """An action whose cost is a numeric function of its arguments (``(increase (total-cost)
    (road-length ?from ?to))``): the planner drops every ground action whose value is unset."""

    action: str
    function: str
    args: tuple[str, ...]
    """The function's arguments: the action's parameter variables or domain constants."""
    guards: tuple[Atom, ...] = ()
    """Positive atoms of static predicates in the precondition over all of ``args`` (``(road
    ?from ?to)``): each initial fact of one names a ground action that needs its value."""


@dataclass(frozen=True)
class ActionSig:
    name: str
    parameters: tuple[tuple[str, ArgTypes], ...]

    @property
    def arity(self) -> int:
        return len(self.parameters)


@dataclass(frozen=True)
class DomainModel:
    """What the rest of the service needs to know about a domain."""

    name: str
    requirements: tuple[str, ...]
    types: Mapping[str, str | None]
    """Each declared type and its parent (``object`` has none)."""
    constants: Mapping[str, str]
    predicates: Mapping[str, PredicateSig]
    actions: Mapping[str, ActionSig]
    has_action_costs: bool
    text: str = field(repr=False)
    changed: frozenset[str] = frozenset()
    """The predicates an action's effect or an axiom can change (the rest are static)."""
    functions: tuple[str, ...] = ()
    """Numeric functions beyond ``total-cost`` (``hiring-cost``): no extraction states them."""
    derived: tuple[str, ...] = ()
    """Predicates defined by axioms (``:derived``)."""
    function_sigs: Mapping[str, PredicateSig] = field(default_factory=dict)
    """The numeric functions of ``functions``, with their argument types."""
    cost_uses: tuple[CostUse, ...] = ()
    """The actions whose cost reads one of ``functions``."""

    def ancestors(self, type_name: str) -> tuple[str, ...]:
        """Return the type and all its supertypes, nearest first."""
        chain: list[str] = []
        current: str | None = type_name
        while current is not None and current not in chain:
            chain.append(current)
            current = self.types.get(current)
        if "object" not in chain:
            chain.append("object")
        return tuple(chain)

    def is_subtype(self, type_name: str, allowed: ArgTypes) -> bool:
        """Tell whether an object of ``type_name`` may fill an argument of ``allowed`` types."""
        chain = self.ancestors(type_name)
        return any(t in chain for t in allowed)


@dataclass(frozen=True)
class Atom:
    predicate: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return "(" + " ".join((self.predicate, *self.args)) + ")"


@dataclass(frozen=True)
class Literal:
    atom: Atom
    negated: bool = False

    def __str__(self) -> str:
        return f"(not {self.atom})" if self.negated else str(self.atom)


@dataclass(frozen=True)
class ProblemModel:
    name: str
    domain_name: str
    objects: Mapping[str, str]
    """Objects declared by the problem itself (not the domain's constants), name → type."""
    init: tuple[Atom, ...]
    goal: tuple[Literal, ...] | None
    """The goal as a conjunction of literals, or None when it uses richer connectives."""
    has_metric: bool
    numbers: tuple[tuple[Atom, float], ...] = ()
    """Initial values of the numeric functions other than ``total-cost`` (``(= (f a) 5)``)."""
    goal_connectives: tuple[str, ...] = ()
    """What the goal uses beyond a conjunction of literals (``or``, ``forall``, ``exists``)."""


@dataclass(frozen=True)
class ParsedTask:
    """A domain and problem parsed together, with the translator's task inside."""

    domain: DomainModel
    problem: ProblemModel
    fd_task: Any = field(repr=False, compare=False)
