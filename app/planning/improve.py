"""Better plans for a task that already has one: searches bounded by the best plan's cost.

The anytime part follows LAMA-2011: lazy weighted A* over the FF and landmark heuristics with
preferred operators and decreasing weights (5, 3, 2, then 1 again and again), each run bounded
by the cost of the best plan so far. Fast Downward's ``bound`` is exclusive, so a run solves
only with a strictly cheaper plan. The optimal part is A* with LM-cut under the same bound: a
plan it finds is optimal; a search that exhausts the bound (exit 13) proves the best plan so far
optimal; one stopped early leaves its f-bound as a lower bound (``downward.progress.f_bound``).

Each step is one planner run, so a caller can give its planner slot back between steps (a
first plan for someone else comes first). ``schedule`` says which step runs next and until when,
from a quality and a budget: the service's background improvement (``app.pipeline.improve``)
and ``duplex bench --quality`` (``app.benchmark.improve``) both follow it. Every plan a step
finds is validated here against the task parsed from the same texts before it counts:
``StepOutcome.improved`` is true only for a valid plan whose validated cost is below the bound.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Generator, Iterator
from dataclasses import dataclass
from enum import StrEnum

from app.planning.downward.configs import PlannerConfig
from app.planning.downward.exitcodes import SEARCH_UNSOLVABLE, SEARCH_UNSOLVABLE_WITHIN_BOUND
from app.planning.downward.progress import f_bound
from app.planning.downward.solve import Outcome, SolveResult, SolverLimits, solve
from app.planning.model.pddl import parse_task
from app.planning.model.quality import PlanQuality
from app.planning.validate import ValidationResult, validate_plan

__all__ = ["ANYTIME_SHARE", "ANYTIME_WEIGHTS", "MIN_STEP_S", "PlanQuality", "Schedule", "Step",
           "StepKind", "StepOutcome", "advance", "anytime_steps", "judge_step", "run_step",
           "schedule", "step_config"]

ANYTIME_WEIGHTS = (5, 3, 2, 1)
"""LAMA-2011's weights after its greedy first search; the last one repeats."""
ANYTIME_SHARE = {PlanQuality.IMPROVE: 0.6, PlanQuality.OPTIMAL: 0.25}
"""The budget's share for the anytime steps; the optimal search has the rest."""
MIN_STEP_S = 0.25
"""Less time than this is not worth a planner run (translating alone takes up to 0.08 s)."""
_PROOF_CODES = frozenset({SEARCH_UNSOLVABLE, SEARCH_UNSOLVABLE_WITHIN_BOUND})
"""Exits of a complete bounded A* that mean no plan costs less than the bound."""


class StepKind(StrEnum):
    ANYTIME = "anytime"
    """Lazy weighted A* (LAMA-2011's iterations): quick, cheaper plans, no proof."""
    OPTIMAL = "optimal"
    """A* with LM-cut: an optimal plan, a proof that the best one is optimal, or a lower bound."""


@dataclass(frozen=True)
class Step:
    kind: StepKind
    weight: int = 1
    """The anytime search's weight on h (``OPTIMAL`` ignores it)."""

    @property
    def name(self) -> str:
        """The config name stored with the attempt."""
        return "astar-lmcut" if self.kind is StepKind.OPTIMAL else f"lama-wastar-w{self.weight}"


def step_config(step: Step, bound: int) -> PlannerConfig:
    """The search of ``step`` for plans cheaper than ``bound``."""
    if step.kind is StepKind.OPTIMAL:
        return PlannerConfig(name=step.name, search=f"astar(lmcut(),bound={bound})", optimal=True,
                             summary=f"A* with LM-cut, plans cheaper than {bound}")
    # The non-unit-cost branch of the driver's seq-sat-lama-2011: right for unit costs too.
    search = (
        "let(hlm,eval_modify_costs(landmark_sum(lm_reasonable_orders_hps(lm_rhw()),pref=true),"
        "cost_type=plusone),let(hff,eval_modify_costs(ff(),cost_type=plusone),"
        f"lazy_wastar([hff,hlm],preferred=[hff,hlm],w={step.weight},bound={bound})))"
    )
    return PlannerConfig(name=step.name, search=search, optimal=False,
                         summary=f"lazy weighted A* (w={step.weight}), plans cheaper than {bound}")


def anytime_steps() -> Iterator[Step]:
    """The anytime searches in order: each weight once, then the last one forever."""
    for weight in ANYTIME_WEIGHTS:
        yield Step(StepKind.ANYTIME, weight)
    while True:
        yield Step(StepKind.ANYTIME, ANYTIME_WEIGHTS[-1])


@dataclass(frozen=True)
class StepOutcome:
    step: Step
    bound: int
    """The cost of the best plan when the step started: only cheaper plans count."""
    result: SolveResult
    validation: ValidationResult | None
    """Of the plan the step found; None when it found none."""
    lower_bound: int | None
    """No plan costs less than this (None: the step says nothing about it)."""
    proven: bool
    """The optimum is known now: ``lower_bound`` is the best plan's cost (this step's if it
    improved, else ``bound``)."""

    @property
    def improved(self) -> bool:
        """A valid plan strictly cheaper than the bound, by the validator's count."""
        v = self.validation
        return v is not None and v.valid and v.cost is not None and v.cost < self.bound

    @property
    def cost(self) -> int | None:
        """The validated cost of the plan found, if valid."""
        v = self.validation
        return v.cost if v is not None and v.valid else None


def run_step(domain_text: str, problem_text: str, step: Step, *, bound: int,
             limits: SolverLimits, cancel: threading.Event | None = None) -> StepOutcome:
    """Run ``step`` for a plan cheaper than ``bound`` and judge what it finds; never raise for
    a hard task (a timeout is an outcome). Raises what ``solve`` raises for a missing planner."""
    result = solve(domain_text, problem_text, config=step_config(step, bound), limits=limits,
                   cancel=cancel)
    return judge_step(domain_text, problem_text, step, bound=bound, result=result)


def judge_step(domain_text: str, problem_text: str, step: Step, *, bound: int,
               result: SolveResult) -> StepOutcome:
    """What ``result`` (a run of ``step`` bounded by ``bound``) says: its plan validated
    against the task, the lower bound and the proof an optimal search gives. A planner's
    claim is never taken alone: an invalid plan improves nothing and proves nothing."""
    validation = None
    if result.outcome is Outcome.SOLVED:
        validation = validate_plan(parse_task(domain_text, problem_text), result.plan)
    if step.kind is not StepKind.OPTIMAL:
        return StepOutcome(step, bound, result, validation, lower_bound=None, proven=False)
    if validation is not None:
        # A* with an admissible heuristic: its plan is optimal, if the validator agrees and it
        # keeps within the bound the search was given (else the run is not what it claims).
        trusted = validation.valid and validation.cost is not None and validation.cost < bound
        return StepOutcome(step, bound, result, validation,
                           lower_bound=validation.cost if trusted else None, proven=trusted)
    if result.outcome is Outcome.UNSOLVABLE and result.exit_code in _PROOF_CODES:
        return StepOutcome(step, bound, result, None, lower_bound=bound, proven=True)
    reached = f_bound(result.stdout) if result.outcome is not Outcome.CANCELLED else None
    lower = None if reached is None else min(reached, bound)
    return StepOutcome(step, bound, result, None, lower_bound=lower,
                       proven=lower is not None and lower >= bound)


@dataclass(frozen=True)
class Schedule:
    """When an improvement's two parts end, on the clock it was made with."""

    anytime_until: float
    """The anytime steps run until then (the quality's ``ANYTIME_SHARE`` of the budget)."""
    deadline: float
    """The optimal step runs until then, with what the anytime steps left."""

    @classmethod
    def of(cls, quality: PlanQuality, budget_s: float, *, now: float) -> Schedule:
        return cls(now + budget_s * ANYTIME_SHARE.get(quality, 0.6), now + budget_s)


ScheduledSteps = Generator[tuple[Step, float], "StepOutcome | None", None]
"""Yields each step with when it must end; is sent what the step found (None: it could not run
before its end)."""


def schedule(plan: Schedule, clock: Callable[[], float] = time.monotonic) -> ScheduledSteps:
    """The steps of an improvement in order: the anytime steps until ``plan.anytime_until``
    (each bounded by the best cost so far, the caller's to keep), up to the first run of the
    smallest weight that finds nothing cheaper, then the optimal step until ``plan.deadline``.
    A step with less than ``MIN_STEP_S`` left is not yielded."""
    steps = anytime_steps()
    step = next(steps)
    while plan.anytime_until - clock() >= MIN_STEP_S:
        ran = yield step, plan.anytime_until
        if ran is None:
            break  # the anytime share is spent (the caller could not run it): on to the proof
        if not ran.improved and step.weight == ANYTIME_WEIGHTS[-1]:
            break  # the smallest weight found nothing cheaper: the optimal search may
        step = next(steps)
    if plan.deadline - clock() >= MIN_STEP_S:
        yield Step(StepKind.OPTIMAL), plan.deadline


def advance(steps: ScheduledSteps, ran: StepOutcome | None) -> tuple[Step, float] | None:
    """The step of ``steps`` after the one that found ``ran`` (the first: None), or None when
    the schedule is over."""
    try:
        return steps.send(ran)
    except StopIteration:
        return None
