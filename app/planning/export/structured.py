"""A plan as a robot backend executes it: each step's typed arguments, what it needs, what it
changes, its cost, and the states it goes through, as the validator stepped it.

Everything here comes from one ``trace_plan`` run of the validator on the same task and plan, so
it is right by construction: the preconditions are the ones the validator checked, the effects the
ones it applied (a ``when`` shows only when its condition held in the state before the step), and
the states the ones it computed. A plan the validator rejects raises ``InvalidPlanError``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from app.planning.domains.glossary import Glossary, Picture
from app.planning.export.preconditions import Condition, split_precondition
from app.planning.model.errors import PlanningError
from app.planning.model.pddl import Atom, ParsedTask
from app.planning.render import say_step
from app.planning.validate.validator import (
    PlanStep,
    State,
    TracedStep,
    ValidationResult,
    trace_plan,
)


class InvalidPlanError(PlanningError):
    """The plan does not run on the task: a step cannot be applied, or the goal is not reached."""

    code = "invalid_plan"

    def __init__(self, result: ValidationResult) -> None:
        super().__init__(f"the plan cannot be exported: {result.reason}")
        self.result = result


@dataclass(frozen=True)
class Argument:
    """One argument of a step: the PDDL parameter it fills and the object, with their types."""

    parameter: str
    """The action's parameter variable, ``?ob``."""
    value: str
    """The object passed, ``b3``."""
    type: str
    """The object's declared type."""
    parameter_types: tuple[str, ...]
    """The types the parameter allows (several for ``(either ...)``)."""


@dataclass(frozen=True)
class StructuredStep:
    number: int
    """1-based position in the plan."""
    action: str
    arguments: tuple[Argument, ...]
    preconditions: tuple[Condition, ...]
    """The ground precondition's conjuncts, each checked in the state before the step."""
    adds: tuple[Atom, ...]
    """The facts the step's effects set true (every ``forall`` instance, the ``when`` taken)."""
    deletes: tuple[Atom, ...]
    """The facts its effects set false; deletes apply before adds, so a fact in both stays true."""
    cost: int
    added: tuple[Atom, ...]
    """The facts true after the step that were false before it (sorted)."""
    removed: tuple[Atom, ...]
    """The facts false after the step that were true before it (sorted)."""
    text: str | None = None
    """The step in plain words, when a glossary was given."""

    @property
    def pddl(self) -> str:
        return "(" + " ".join((self.action, *(a.value for a in self.arguments))) + ")"

    def __str__(self) -> str:
        return self.pddl


@dataclass(frozen=True)
class StructuredPlan:
    """A validated plan step by step: each step's action, arguments, preconditions and effects,
    and the state after each step (``state_at``); what every export format (JSON, PDDL, BT) is
    written from."""

    domain: str
    problem: str
    initial_state: tuple[Atom, ...]
    """Every fact true before the first step (sorted); equality atoms are left out."""
    steps: tuple[StructuredStep, ...]
    cost: int
    """The validator's plan cost: the sum of action costs with ``total-cost``, else the steps."""
    unit_cost: bool
    """Whether every action costs 1 (Fast Downward's "unit cost"), so the cost counts steps."""
    predicate_parameters: Mapping[str, tuple[str, ...]] = field(repr=False, compare=False)
    """Each predicate's declared parameter variables (``on`` → ``("?x", "?y")``)."""
    states: tuple[State, ...] = field(repr=False, compare=False)
    """The validator's states: ``states[0]`` the initial one, ``states[k]`` after step k."""
    objects: tuple[tuple[str, str], ...] = ()
    """Every object of the task, the domain's constants first: (name, type)."""
    picture: Picture = Picture.STATE
    """How the dashboard draws a state: the glossary's ``picture``."""

    def state_at(self, k: int) -> frozenset[Atom]:
        """Return the facts true after step ``k`` (0: the initial state); IndexError outside
        0..len(steps)."""
        if not 0 <= k <= len(self.steps):
            raise IndexError(f"no state after step {k}: the plan has {len(self.steps)} step(s)")
        return frozenset(_atoms(self.states[k]))


def _atoms(facts: Iterable[tuple[str, ...]]) -> list[Atom]:
    return [Atom(fact[0], tuple(fact[1:])) for fact in facts]


def _sorted_atoms(facts: Iterable[tuple[str, ...]]) -> tuple[Atom, ...]:
    return tuple(_atoms(sorted(facts)))


def _step(number: int, traced: TracedStep, glossary: Glossary | None) -> StructuredStep:
    arguments = tuple(
        Argument(variable, value, declared, allowed)
        for (variable, allowed), value, declared in zip(
            traced.parameters, traced.step.args, traced.argument_types, strict=True
        )
    )
    return StructuredStep(
        number=number,
        action=traced.step.name,
        arguments=arguments,
        preconditions=split_precondition(traced.precondition),
        adds=tuple(_atoms(traced.adds)),
        deletes=tuple(_atoms(traced.deletes)),
        cost=traced.cost,
        added=_sorted_atoms(traced.after - traced.before),
        removed=_sorted_atoms(traced.before - traced.after),
        text=say_step(glossary, str(traced.step)) if glossary is not None else None,
    )


def _domain_is_unit_cost(task: ParsedTask) -> bool:
    """Tell whether every action costs 1, as Fast Downward decides "unit cost" (for a domain with
    ``total-cost``: each action increases it by the constant 1)."""
    if not task.domain.has_action_costs:
        return True
    for action in task.fd_task.actions:
        cost: Any = action.cost
        if cost is None or getattr(cost.expression, "value", None) != 1:
            return False
    return True


def structured_plan(
    task: ParsedTask,
    plan: str | Sequence[str] | Sequence[PlanStep],
    glossary: Glossary | None = None,
) -> StructuredPlan:
    """Step the plan with the validator and return it in full detail.

    Raises ``InvalidPlanError`` (with the validator's result, naming the failing step or the unmet
    goals) when the plan does not solve the task, ``PlanSyntaxError`` for unreadable plan text.
    """
    result, initial, traced = trace_plan(task, plan)
    if not result.valid:
        raise InvalidPlanError(result)
    steps = tuple(_step(number, t, glossary) for number, t in enumerate(traced, start=1))
    assert result.cost is not None  # a valid plan has a cost
    return StructuredPlan(
        domain=task.domain.name,
        problem=task.problem.name,
        initial_state=_sorted_atoms(initial),
        steps=steps,
        cost=result.cost,
        unit_cost=_domain_is_unit_cost(task) and all(s.cost == 1 for s in steps),
        predicate_parameters=MappingProxyType({
            str(p.name): tuple(str(a.name) for a in p.arguments)
            for p in task.fd_task.predicates
            if p.name != "="
        }),
        states=(initial, *(t.after for t in traced)),
        objects=(*task.domain.constants.items(), *task.problem.objects.items()),
        picture=glossary.picture if glossary is not None else Picture.STATE,
    )
