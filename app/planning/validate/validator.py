"""Validate a plan against a parsed task, with VAL's semantics.

The validator is independent of the planner's search: it works on the translator's *parsed*
(not grounded) task and simulates the plan step by step under the closed-world assumption.
Each step must name a known action with the right number of arguments, all of them declared
objects (or domain constants) of the parameter's type, and its precondition must hold. Its
effects are then applied as VAL applies them: every effect, including the condition of a
``when`` and each instance of a ``forall``, is evaluated in the state *before* the step, and
the deletes are applied before the adds (so an atom both deleted and added ends up true).
Every state holds its derived atoms (``axioms``: the axioms' stratified fixpoint over its basic
atoms), so conditions read derived predicates like any other. After the last step the goal
must hold.

Conditions are compiled once per action into small node objects (``Condition``) that both test a
state and, on failure, say which ground literals are unsatisfied, so the two can never disagree.
States are frozensets of flat tuples ``(predicate, arg, ...)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from app.planning.model.pddl import ParsedTask, parse_task
from app.planning.model.plan_text import PlanForm, PlanStep, ReadPlan, parse_plan, read_plan
from app.planning.validate.actions import Action, CompiledTask, compile_task
from app.planning.validate.conditions import Env, Fact, State, dedupe, ground

__all__ = [
    "Execution",
    "PlanForm",
    "PlanStep",
    "State",
    "ValidationResult",
    "execute_plan",
    "parse_plan",
    "read_plan",
    "validate_plan",
    "validate_texts",
]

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
    plan_form: PlanForm = field(default=PlanForm.PLAIN, compare=False)
    """How the plan was written; JSON names it only when it was timestamped."""

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "valid": self.valid,
            "failed_step": self.failed_step,
            "reason": self.reason,
            "unsatisfied": list(self.unsatisfied),
            "unmet_goals": list(self.unmet_goals),
            "cost": self.cost,
            "steps": self.steps,
        }
        if self.plan_form is PlanForm.TIMESTAMPED:
            data["plan_form"] = str(self.plan_form)
        return data


@dataclass(frozen=True)
class Execution:
    """A validation together with the state it ended in, for diagnostics and tests."""

    result: ValidationResult
    final_state: State = field(repr=False)
    """The state after the last step applied: after the whole plan, or before the failed step."""


# --- simulation ------------------------------------------------------------------------------


@dataclass(frozen=True)
class _StepFailure:
    reason: str
    unsatisfied: tuple[str, ...] = ()


def _listing(items: Sequence[str]) -> str:
    shown = ", ".join(items[:_MAX_LISTED])
    more = len(items) - _MAX_LISTED
    return shown + (f" and {more} more" if more > 0 else "")


def _bind(action: Action, step: PlanStep, number: int, model: CompiledTask) -> Env | _StepFailure:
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
            f"{head} names {_listing(dedupe(unknown))}, which is neither an object of the "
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


def _step_cost(action: Action, env: Env, model: CompiledTask) -> int | None:
    cost = action.cost
    if cost.constant is not None:
        return cost.constant
    return model.world.numbers.get((cost.function, ground(cost.args, env)))


def _apply(action: Action, state: State, env: Env, model: CompiledTask) -> State:
    """Apply the effects VAL's way: all read ``state``; deletes first, then adds; then the
    derived atoms of the new state (effects set basic atoms only)."""
    adds: list[Fact] = []
    deletes: list[Fact] = []
    for effect in action.effects:
        (deletes if effect.negated else adds).extend(effect.facts(state, env))
    if not adds and not deletes:
        return state
    return model.axioms.closure(state.difference(deletes).union(adds))


def _normalise(plan: str | Sequence[str] | Sequence[PlanStep]) -> ReadPlan:
    if isinstance(plan, str):
        return read_plan(plan)
    if all(isinstance(s, PlanStep) for s in plan):
        return ReadPlan(tuple(s for s in plan if isinstance(s, PlanStep)), PlanForm.LIST)
    return read_plan([str(s) for s in plan])


def _check_step(
    action: Action | None, step: PlanStep, number: int, state: State, model: CompiledTask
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
    missing = dedupe(action.precondition.unsatisfied(state, env))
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


def _run(model: CompiledTask, steps: tuple[PlanStep, ...]) -> Execution:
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
        state = _apply(action, state, env, model)
    plan_cost = total if model.uses_costs else count
    if model.goal.holds(state, {}):
        return Execution(ValidationResult(True, None, "", (), (), plan_cost, count), state)
    unmet = dedupe(model.goal.unsatisfied(state, {}))
    reason = (
        f"All {count} step(s) apply, but the goal is not reached: {_listing(unmet)} "
        "must hold at the end."
    )
    return Execution(ValidationResult(False, None, reason, (), unmet, plan_cost, count), state)


def execute_plan(task: ParsedTask, plan: str | Sequence[str] | Sequence[PlanStep]) -> Execution:
    """Simulate the plan and return the verdict with the state it ended in.

    Raises ``PlanSyntaxError`` when plan text is not a sequence of ground actions, and
    ``UnstratifiedAxiomsError`` for derived predicates that PDDL 2.2 gives no meaning.
    """
    read = _normalise(plan)
    execution = _run(compile_task(task), read.steps)
    return replace(execution, result=replace(execution.result, plan_form=read.form))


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


# --- the steps in detail (for app.planning.export) ---------------------------------------------


@dataclass(frozen=True)
class TracedStep:
    """One step as the validator applied it: what it needed, what it set, the states around it."""

    step: PlanStep
    parameters: tuple[tuple[str, tuple[str, ...]], ...]
    """The action's parameter variables (``?ob``), each with the types it allows."""
    argument_types: tuple[str, ...]
    """The declared type of each argument object."""
    precondition: str
    """The ground precondition as the validator tested it, in PDDL (``(and (clear b1) ...)``)."""
    adds: tuple[Fact, ...]
    """The facts the effects set true: the ``when`` branches taken, every ``forall`` instance."""
    deletes: tuple[Fact, ...]
    cost: int
    """What the step adds to the plan's cost (1 when the domain has no ``total-cost``)."""
    before: State = field(repr=False)
    after: State = field(repr=False)


def trace_plan(
    task: ParsedTask, plan: str | Sequence[str] | Sequence[PlanStep]
) -> tuple[ValidationResult, State, tuple[TracedStep, ...]]:
    """Simulate the plan as ``execute_plan`` does; return the verdict, the initial state and the
    detail of every step that applied (all of them when no step failed)."""
    model = compile_task(task)
    steps = _normalise(plan).steps
    result = _run(model, steps).result
    applied = steps if result.failed_step is None else steps[: result.failed_step - 1]
    traced: list[TracedStep] = []
    state = model.world.init
    for step in applied:
        action = model.actions[step.name]
        env = dict(zip((v for v, _ in action.parameters), step.args, strict=True))
        adds: list[Fact] = []
        deletes: list[Fact] = []
        for effect in action.effects:
            (deletes if effect.negated else adds).extend(effect.facts(state, env))
        cost = _step_cost(action, env, model) if model.uses_costs else 1
        assert cost is not None  # _run fails a step whose cost the initial state does not set
        after = _apply(action, state, env, model)
        traced.append(TracedStep(
            step=step,
            parameters=action.parameters,
            argument_types=tuple(model.world.object_types[a] for a in step.args),
            precondition=action.precondition.render(env),
            adds=tuple(dict.fromkeys(adds)),
            deletes=tuple(dict.fromkeys(deletes)),
            cost=cost,
            before=state,
            after=after,
        ))
        state = after
    return result, model.world.init, tuple(traced)
