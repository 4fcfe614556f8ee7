"""Validate a plan against a parsed task, with VAL's semantics.

The validator is independent of the planner's search: it works on the translator's *parsed*
(not grounded) task and simulates the plan step by step under the closed-world assumption.
Each step must name a known action with the right number of arguments, all of them declared
objects (or domain constants) of the parameter's type, and its precondition must hold. Its
effects are then applied as VAL applies them: every effect, including the condition of a
``when`` and each instance of a ``forall``, is evaluated in the state *before* the step, and
the deletes are applied before the adds (so an atom both deleted and added ends up true).
After the last step the goal must hold.

Conditions are compiled once per action into small node objects (``_Cond``) that both test a
state and, on failure, say which ground literals are unsatisfied, so the two can never disagree.
States are frozensets of flat tuples ``(predicate, arg, ...)``.
"""

from __future__ import annotations

import io
import itertools
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from fast_downward.translate import pddl as fd
from fast_downward.translate.pddl_parser import lisp_parser
from fast_downward.translate.pddl_parser import parsing_functions as fd_parsing

from app.planning.errors import PlanningError
from app.planning.pddl import ParsedTask, parse_task
from app.planning.plan_text import PlanStep, parse_plan

__all__ = [
    "Execution",
    "PlanStep",
    "State",
    "ValidationResult",
    "execute_plan",
    "parse_plan",
    "validate_plan",
    "validate_texts",
]

Fact = tuple[str, ...]
"""A ground atom as ``(predicate, arg, ...)``."""
State = frozenset[Fact]
Env = dict[str, str]
"""Variable bindings, ``?x`` → object name."""

# Quoting every unsatisfied literal of a huge forall would drown the one a person must fix.
_MAX_LISTED = 8


@dataclass(frozen=True)
class ValidationResult:
    """The verdict on one plan."""

    valid: bool
    failed_step: int | None
    """1-based number of the first step that cannot be applied; None when every step applied."""
    reason: str
    """One sentence a person can act on; "" when the plan is valid."""
    unsatisfied: tuple[str, ...] = ()
    """The failed step's unsatisfied precondition literals, in PDDL (``(clear b1)``)."""
    unmet_goals: tuple[str, ...] = ()
    """Goal literals that do not hold after the last step (only when every step applied)."""
    cost: int | None = None
    """Sum of the action costs when the domain uses ``total-cost``, else the number of steps;
    None when a step cannot be applied."""
    steps: int = 0
    """Number of steps in the plan."""

    def to_json(self) -> dict[str, Any]:
        return {
            "valid": self.valid,
            "failed_step": self.failed_step,
            "reason": self.reason,
            "unsatisfied": list(self.unsatisfied),
            "unmet_goals": list(self.unmet_goals),
            "cost": self.cost,
            "steps": self.steps,
        }


@dataclass(frozen=True)
class Execution:
    """A validation together with the state it ended in, for diagnostics and tests."""

    result: ValidationResult
    final_state: State = field(repr=False)
    """The state after the last step applied: after the whole plan, or before the failed step."""


# --- types and objects -----------------------------------------------------------------------


def _type_names(type_name: Any) -> tuple[str, ...]:
    """Return the types a declared type allows: one name, or the members of ``(either ...)``."""
    if isinstance(type_name, list | tuple):
        return tuple(str(t) for t in type_name if t != "either")
    return (str(type_name),)


@dataclass(frozen=True)
class _World:
    """The task's objects, their types, the initial state and the initial numeric values."""

    object_types: Mapping[str, str]
    """Object (or constant) → its declared type."""
    kinds: Mapping[str, frozenset[str]]
    """Object → its type and all supertypes (``object`` included)."""
    members: Mapping[str, tuple[str, ...]]
    """Type → the objects of that type or a subtype, in declaration order."""
    init: State
    numbers: Mapping[tuple[str, tuple[str, ...]], int]
    """Initial values of numeric functions, e.g. ``("road-length", ("a", "b"))`` → 7."""

    def objects_of(self, type_name: Any) -> tuple[str, ...]:
        names = _type_names(type_name)
        if len(names) == 1:
            return self.members.get(names[0], ())
        wanted = set(names)
        return tuple(o for o, kinds in self.kinds.items() if kinds & wanted)


def _world(task: Any) -> _World:
    parents = {t.name: t.basetype_name for t in task.types}

    def ancestors(type_name: str) -> frozenset[str]:
        chain: list[str] = []
        current: str | None = type_name
        while current is not None and current not in chain:
            chain.append(current)
            current = parents.get(current)
        return frozenset((*chain, "object"))

    object_types = {o.name: str(o.type_name) for o in task.objects}
    kinds = {name: ancestors(type_name) for name, type_name in object_types.items()}
    members: dict[str, list[str]] = {}
    for name, object_kinds in kinds.items():
        for kind in object_kinds:
            members.setdefault(kind, []).append(name)
    init: set[Fact] = set()
    numbers: dict[tuple[str, tuple[str, ...]], int] = {}
    for item in task.init:
        if isinstance(item, fd.Assign):
            fluent = item.fluent
            numbers[(fluent.symbol, tuple(fluent.args))] = int(item.expression.value)
        elif isinstance(item, fd.Atom) and item.predicate != "=":
            init.add((item.predicate, *item.args))
    return _World(
        object_types=object_types,
        kinds=kinds,
        members={t: tuple(objs) for t, objs in members.items()},
        init=frozenset(init),
        numbers=numbers,
    )


# --- conditions ------------------------------------------------------------------------------


def _ground(args: tuple[str, ...], env: Env) -> tuple[str, ...]:
    return tuple(map(env.get, args, args))


class _Cond:
    """A compiled condition: test a state, list what is unsatisfied, render as PDDL."""

    def holds(self, state: State, env: Env) -> bool:
        raise NotImplementedError

    def unsatisfied(self, state: State, env: Env) -> list[str]:
        """Return the ground literals that make this (failing) condition false."""
        return [self.render(env)]

    def render(self, env: Env) -> str:
        raise NotImplementedError


class _Constant(_Cond):
    def __init__(self, value: bool) -> None:
        self.value = value

    def holds(self, state: State, env: Env) -> bool:
        return self.value

    def render(self, env: Env) -> str:
        # PDDL has no true/false literals: an empty conjunction is true, an empty disjunction false.
        return "(and)" if self.value else "(or)"


class _Literal(_Cond):
    """An atom or its negation; ``=`` compares the objects, never the state."""

    def __init__(self, literal: Any) -> None:
        # (The translator refuses types used as unary predicates, so none reach here.)
        self.negated = bool(literal.negated)
        self.args: tuple[str, ...] = tuple(literal.args)
        self.predicate = str(literal.predicate)
        self.is_equality = self.predicate == "="

    def holds(self, state: State, env: Env) -> bool:
        args = _ground(self.args, env)
        if self.is_equality:
            return (args[0] == args[1]) != self.negated
        return ((self.predicate, *args) in state) != self.negated

    def render(self, env: Env) -> str:
        atom = "(" + " ".join((self.predicate, *_ground(self.args, env))) + ")"
        return f"(not {atom})" if self.negated else atom


class _Junction(_Cond):
    def __init__(self, parts: Sequence[_Cond], is_and: bool) -> None:
        self.parts = tuple(parts)
        self.is_and = is_and

    def holds(self, state: State, env: Env) -> bool:
        if self.is_and:
            return all(p.holds(state, env) for p in self.parts)
        return any(p.holds(state, env) for p in self.parts)

    def unsatisfied(self, state: State, env: Env) -> list[str]:
        if not self.is_and:
            # Any one disjunct would do: the person needs to see the whole choice.
            return [self.render(env)]
        found: list[str] = []
        for part in self.parts:
            if not part.holds(state, env):
                found.extend(part.unsatisfied(state, env))
        return found

    def render(self, env: Env) -> str:
        word = "and" if self.is_and else "or"
        return "(" + " ".join((word, *(p.render(env) for p in self.parts))) + ")"


class _Quantified(_Cond):
    def __init__(self, condition: Any, body: _Cond, world: _World, is_forall: bool) -> None:
        self.variables = tuple(str(p.name) for p in condition.parameters)
        self.type_names = tuple(_type_names(p.type_name) for p in condition.parameters)
        self.domains = tuple(world.objects_of(p.type_name) for p in condition.parameters)
        self.body = body
        self.is_forall = is_forall

    def _bindings(self, env: Env) -> Iterable[Env]:
        for values in itertools.product(*self.domains):
            inner = dict(env)
            inner.update(zip(self.variables, values, strict=True))
            yield inner

    def holds(self, state: State, env: Env) -> bool:
        if self.is_forall:
            return all(self.body.holds(state, inner) for inner in self._bindings(env))
        return any(self.body.holds(state, inner) for inner in self._bindings(env))

    def unsatisfied(self, state: State, env: Env) -> list[str]:
        if not self.is_forall:
            return [self.render(env)]
        found: list[str] = []
        for inner in self._bindings(env):
            if not self.body.holds(state, inner):
                found.extend(self.body.unsatisfied(state, inner))
        return found

    def render(self, env: Env) -> str:
        declared = " ".join(
            f"{v} - {t[0]}" if len(t) == 1 else f"{v} - (either {' '.join(t)})"
            for v, t in zip(self.variables, self.type_names, strict=True)
        )
        word = "forall" if self.is_forall else "exists"
        return f"({word} ({declared}) {self.body.render(env)})"


def _compile(condition: Any, world: _World) -> _Cond:
    """Compile a translator condition (already in negation normal form) into a ``_Cond``."""
    if isinstance(condition, fd.Literal):
        return _Literal(condition)
    if isinstance(condition, fd.Truth):
        return _Constant(True)
    if isinstance(condition, fd.Falsity):
        return _Constant(False)
    if isinstance(condition, fd.Conjunction | fd.Disjunction):
        parts = [_compile(p, world) for p in condition.parts]
        return _Junction(parts, is_and=isinstance(condition, fd.Conjunction))
    if isinstance(condition, fd.UniversalCondition | fd.ExistentialCondition):
        body = _compile(condition.parts[0], world)
        is_forall = isinstance(condition, fd.UniversalCondition)
        return _Quantified(condition, body, world, is_forall=is_forall)
    raise PlanningError(f"the validator cannot evaluate the condition {condition!r}")


def _dedupe(items: Iterable[str]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(items))


# --- actions ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Effect:
    """One literal an action sets, for each binding of its ``forall`` variables, if ``when``."""

    variables: tuple[str, ...]
    domains: tuple[tuple[str, ...], ...]
    condition: _Cond | None
    predicate: str
    args: tuple[str, ...]
    negated: bool

    def facts(self, state: State, env: Env) -> Iterable[Fact]:
        """Yield the facts this effect sets in ``state`` (the state before the step)."""
        if not self.variables:
            if self.condition is None or self.condition.holds(state, env):
                yield (self.predicate, *_ground(self.args, env))
            return
        for values in itertools.product(*self.domains):
            inner = dict(env)
            inner.update(zip(self.variables, values, strict=True))
            if self.condition is None or self.condition.holds(state, inner):
                yield (self.predicate, *_ground(self.args, inner))


@dataclass(frozen=True)
class _Cost:
    """What a step adds to ``total-cost``: a number, or a numeric function of the arguments."""

    constant: int | None
    function: str = ""
    args: tuple[str, ...] = ()

    def render(self, env: Env) -> str:
        return "(" + " ".join((self.function, *_ground(self.args, env))) + ")"


@dataclass(frozen=True)
class _Action:
    name: str
    parameters: tuple[tuple[str, tuple[str, ...]], ...]
    """Each parameter variable with the types it allows."""
    precondition: _Cond
    effects: tuple[_Effect, ...]
    cost: _Cost


def _compile_effect(effect: Any, world: _World) -> _Effect | None:
    literal = effect.literal
    if literal.predicate == "=":
        return None  # Equality is fixed by the objects; no effect can change it.
    condition = (
        None if isinstance(effect.condition, fd.Truth) else _compile(effect.condition, world)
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


def _compile_action(action: Any, world: _World) -> _Action:
    external = action.parameters[: action.num_external_parameters]
    effects = (_compile_effect(e, world) for e in action.effects)
    return _Action(
        name=str(action.name),
        parameters=tuple((str(p.name), _type_names(p.type_name)) for p in external),
        precondition=_compile(action.precondition, world),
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
class _Model:
    world: _World
    actions: Mapping[str, _Action]
    goal: _Cond
    uses_costs: bool


def _model(task: ParsedTask) -> _Model:
    fd_task = task.fd_task
    if fd_task.axioms:
        raise PlanningError(
            "the validator does not support derived predicates (:derived); "
            "validate this domain with VAL"
        )
    world = _world(fd_task)
    actions = [*fd_task.actions, *_effectless_actions(task)]
    return _Model(
        world=world,
        actions={a.name: _compile_action(a, world) for a in actions},
        goal=_compile(fd_task.goal, world),
        uses_costs=task.domain.has_action_costs,
    )


# --- simulation ------------------------------------------------------------------------------


@dataclass(frozen=True)
class _StepFailure:
    reason: str
    unsatisfied: tuple[str, ...] = ()


def _listing(items: Sequence[str]) -> str:
    shown = ", ".join(items[:_MAX_LISTED])
    more = len(items) - _MAX_LISTED
    return shown + (f" and {more} more" if more > 0 else "")


def _bind(action: _Action, step: PlanStep, number: int, model: _Model) -> Env | _StepFailure:
    """Bind the step's arguments to the action's parameters, checking arity, objects, types."""
    head = f"Step {number} {step}"
    if len(step.args) != len(action.parameters):
        wanted = " ".join(v for v, _ in action.parameters) or "no arguments"
        return _StepFailure(
            f"{head} gives {len(step.args)} argument(s), but {action.name} takes "
            f"{len(action.parameters)} ({wanted})."
        )
    unknown = [a for a in step.args if a not in model.world.object_types]
    if unknown:
        return _StepFailure(
            f"{head} names {_listing(_dedupe(unknown))}, which is neither an object of the "
            "problem nor a constant of the domain."
        )
    for arg, (variable, allowed) in zip(step.args, action.parameters, strict=True):
        if not model.world.kinds[arg] & set(allowed):
            wanted = allowed[0] if len(allowed) == 1 else "one of " + ", ".join(allowed)
            return _StepFailure(
                f"{head} passes {arg} (of type {model.world.object_types[arg]}) as {variable}, "
                f"which must be of type {wanted}."
            )
    return dict(zip((v for v, _ in action.parameters), step.args, strict=True))


def _step_cost(action: _Action, env: Env, model: _Model) -> int | None:
    cost = action.cost
    if cost.constant is not None:
        return cost.constant
    return model.world.numbers.get((cost.function, _ground(cost.args, env)))


def _apply(action: _Action, state: State, env: Env) -> State:
    """Apply the effects VAL's way: all read ``state``; deletes first, then adds."""
    adds: list[Fact] = []
    deletes: list[Fact] = []
    for effect in action.effects:
        (deletes if effect.negated else adds).extend(effect.facts(state, env))
    if not adds and not deletes:
        return state
    return state.difference(deletes).union(adds)


def _normalise(plan: str | Sequence[str] | Sequence[PlanStep]) -> tuple[PlanStep, ...]:
    if isinstance(plan, str):
        return parse_plan(plan)
    if all(isinstance(s, PlanStep) for s in plan):
        return tuple(s for s in plan if isinstance(s, PlanStep))
    return parse_plan([str(s) for s in plan])


def _check_step(
    action: _Action | None, step: PlanStep, number: int, state: State, model: _Model
) -> Env | _StepFailure:
    """Return the step's bindings when it can be applied in ``state``, else why not."""
    if action is None:
        known = ", ".join(sorted(model.actions)) or "none"
        return _StepFailure(
            f"Step {number} {step} uses the unknown action '{step.name}'; "
            f"the domain's actions are: {known}."
        )
    env = _bind(action, step, number, model)
    if isinstance(env, _StepFailure) or action.precondition.holds(state, env):
        return env
    missing = _dedupe(action.precondition.unsatisfied(state, env))
    return _StepFailure(
        f"Step {number} {step} cannot be applied because its precondition is not satisfied: "
        f"{_listing(missing)} must hold before it.",
        missing,
    )


def _failed(number: int, failure: _StepFailure, count: int, state: State) -> Execution:
    result = ValidationResult(
        valid=False,
        failed_step=number,
        reason=failure.reason,
        unsatisfied=failure.unsatisfied,
        unmet_goals=(),
        cost=None,
        steps=count,
    )
    return Execution(result, state)


def _run(model: _Model, steps: tuple[PlanStep, ...]) -> Execution:
    state = model.world.init
    total = 0
    count = len(steps)
    for number, step in enumerate(steps, start=1):
        action = model.actions.get(step.name)
        env = _check_step(action, step, number, state, model)
        if isinstance(env, _StepFailure):
            return _failed(number, env, count, state)
        assert action is not None  # _check_step fails every step of an unknown action
        if model.uses_costs:
            cost = _step_cost(action, env, model)
            if cost is None:
                what = action.cost.render(env)
                reason = f"Step {number} {step} costs {what}, which the initial state does not set."
                return _failed(number, _StepFailure(reason), count, state)
            total += cost
        state = _apply(action, state, env)
    plan_cost = total if model.uses_costs else count
    if model.goal.holds(state, {}):
        return Execution(ValidationResult(True, None, "", (), (), plan_cost, count), state)
    unmet = _dedupe(model.goal.unsatisfied(state, {}))
    reason = (
        f"All {count} step(s) apply, but the goal is not reached: {_listing(unmet)} "
        "must hold at the end."
    )
    return Execution(ValidationResult(False, None, reason, (), unmet, plan_cost, count), state)


def execute_plan(task: ParsedTask, plan: str | Sequence[str] | Sequence[PlanStep]) -> Execution:
    """Simulate the plan and return the verdict with the state it ended in.

    Raises ``PlanSyntaxError`` when plan text is not a sequence of ground actions, and
    ``PlanningError`` for a domain the validator cannot evaluate (derived predicates).
    """
    return _run(_model(task), _normalise(plan))


def validate_plan(
    task: ParsedTask, plan: str | Sequence[str] | Sequence[PlanStep]
) -> ValidationResult:
    """Validate the plan on the task; the result names the first failing step or unmet goals."""
    return execute_plan(task, plan).result


def validate_texts(
    domain_text: str, problem_text: str, plan: str | Sequence[str]
) -> ValidationResult:
    """Parse the domain and problem (``PDDLParseError`` on bad PDDL), then validate the plan."""
    return validate_plan(parse_task(domain_text, problem_text), plan)
