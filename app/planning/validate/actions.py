"""The validator's actions: effects, costs and preconditions compiled once per action."""

from __future__ import annotations

import io
import itertools
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from typing import Any

from fast_downward.translate import pddl as fd
from fast_downward.translate.pddl_parser import lisp_parser
from fast_downward.translate.pddl_parser import parsing_functions as fd_parsing

from app.planning.model.pddl import ParsedTask
from app.planning.validate.axioms import NO_AXIOMS, Axioms, compile_axioms
from app.planning.validate.conditions import (
    Condition,
    Env,
    Fact,
    State,
    World,
    build_world,
    compile_condition,
    ground,
    type_names,
)

# --- actions ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Effect:
    """One literal an action sets, for each binding of its ``forall`` variables, if ``when``."""

    variables: tuple[str, ...]
    domains: tuple[tuple[str, ...], ...]
    condition: Condition | None
    predicate: str
    args: tuple[str, ...]
    negated: bool

    def facts(self, state: State, env: Env) -> Iterable[Fact]:
        """Yield the facts this effect sets in ``state`` (the state before the step)."""
        if not self.variables:
            if self.condition is None or self.condition.holds(state, env):
                yield (self.predicate, *ground(self.args, env))
            return
        for values in itertools.product(*self.domains):
            inner = dict(env)
            inner.update(zip(self.variables, values, strict=True))
            if self.condition is None or self.condition.holds(state, inner):
                yield (self.predicate, *ground(self.args, inner))


@dataclass(frozen=True)
class _Cost:
    """What a step adds to ``total-cost``: a number, or a numeric function of the arguments."""

    constant: int | None
    function: str = ""
    args: tuple[str, ...] = ()

    def render(self, env: Env) -> str:
        return "(" + " ".join((self.function, *ground(self.args, env))) + ")"


@dataclass(frozen=True)
class Action:
    name: str
    parameters: tuple[tuple[str, tuple[str, ...]], ...]
    """Each parameter variable with the types it allows."""
    precondition: Condition
    effects: tuple[_Effect, ...]
    cost: _Cost


def _compile_effect(effect: Any, world: World) -> _Effect | None:
    literal = effect.literal
    if literal.predicate == "=":
        return None  # Equality is fixed by the objects; no effect can change it.
    condition = (
        None if isinstance(effect.condition, fd.Truth) else compile_condition(effect.condition, world)
    )
    return _Effect(
        variables=tuple(str(p.name) for p in effect.parameters),
        domains=tuple(world.objects_of(p.type_name) for p in effect.parameters),
        condition=condition,
        predicate=str(literal.predicate),
        args=tuple(literal.args),
        negated=bool(literal.negated),
    )


def _compile_cost(cost: Any) -> _Cost:
    if cost is None:
        return _Cost(0)  # As in Fast Downward: an action without a cost effect costs nothing.
    expression = cost.expression
    if isinstance(expression, fd.NumericConstant):
        return _Cost(int(expression.value))
    return _Cost(None, str(expression.symbol), tuple(expression.args))


def _compile_action(action: Any, world: World) -> Action:
    external = action.parameters[: action.num_external_parameters]
    effects = (_compile_effect(e, world) for e in action.effects)
    return Action(
        name=str(action.name),
        parameters=tuple((str(p.name), type_names(p.type_name)) for p in external),
        precondition=compile_condition(action.precondition, world),
        effects=tuple(e for e in effects if e is not None),
        cost=_compile_cost(action.cost),
    )


_ACTION_HEAD = re.compile(r"\(\s*:action\b", re.IGNORECASE)


def _effectless_actions(task: ParsedTask) -> list[Any]:
    """Rebuild the actions the translator dropped for having no effect (e.g. only a cost).

    The translator discards them (they cannot help a planner), but VAL applies them, so a plan
    may name one. Only reparses the domain when its text has more actions than the task.
    """
    text = "\n".join(line.split(";", 1)[0] for line in task.domain.text.splitlines())
    known = {a.name for a in task.fd_task.actions}
    if len(_ACTION_HEAD.findall(text)) <= len(known):
        return []
    lisp = lisp_parser.parse_nested_list(io.StringIO(text))
    context = fd_parsing.Context()
    parts = list(fd_parsing.parse_domain_pddl(context, lisp))
    type_dict, constants, predicate_dict = parts[3], parts[4], parts[6]
    constant_names = {c.name for c in constants}
    rebuilt: list[Any] = []
    for entry in lisp[2:]:
        if not (isinstance(entry, list) and entry[:1] == [":action"] and len(entry) > 1):
            continue
        if entry[1] in known:
            continue
        fields = dict(zip(entry[2::2], entry[3::2], strict=False))
        parameters = fd_parsing.parse_typed_list(
            context, fields.get(":parameters", []), only_variables=True
        )
        names = constant_names | {p.name for p in parameters}
        precondition = (
            fd_parsing.parse_condition(
                context, fields[":precondition"], type_dict, predicate_dict, names
            )
            if fields.get(":precondition")
            else fd.Conjunction([])
        )
        effect = fields.get(":effect")
        cost = (
            fd_parsing.parse_effects(context, effect, [], type_dict, predicate_dict, names)
            if effect
            else None
        )
        rebuilt.append(fd.Action(entry[1], parameters, len(parameters), precondition, [], cost))
    return rebuilt


@dataclass(frozen=True)
class CompiledTask:
    world: World
    actions: Mapping[str, Action]
    goal: Condition
    uses_costs: bool
    axioms: Axioms = NO_AXIOMS
    """Gives each state after a step its derived atoms (``:derived``)."""


def compile_task(task: ParsedTask) -> CompiledTask:
    """Compile the task for simulation; its initial state holds its derived atoms too. Raises
    ``UnstratifiedAxiomsError`` for axioms PDDL 2.2 gives no meaning."""
    fd_task = task.fd_task
    world = build_world(fd_task)
    axioms = compile_axioms(fd_task.axioms, world)
    actions = [*fd_task.actions, *_effectless_actions(task)]
    return CompiledTask(
        world=replace(world, init=axioms.closure(world.init)),
        actions={a.name: _compile_action(a, world) for a in actions},
        goal=compile_condition(fd_task.goal, world),
        uses_costs=task.domain.has_action_costs,
        axioms=axioms,
    )
