"""The cost-bounded search steps of background improvement (app/planning/improve.py), on real
Fast Downward: a step finds only strictly cheaper plans, counts only what the validator accepts,
and an optimal step proves optimality or leaves a lower bound, never more than it knows."""

from __future__ import annotations

from dataclasses import replace
from functools import cache

from support.blocks import DOMAIN, LARGE, LARGE_FIRST_COST, SMALL, SMALL_FIRST_COST, SMALL_OPTIMAL_COST

from app.planning.downward.solve import Outcome, SolveResult, SolverLimits, solve
from app.planning.improve import (
    MIN_STEP_S,
    PlanQuality,
    Schedule,
    Step,
    StepKind,
    StepOutcome,
    advance,
    anytime_steps,
    judge_step,
    run_step,
    schedule,
)

LIMITS = SolverLimits(time_limit_s=20)


def test_anytime_steps_follow_lama_weights_and_repeat_the_last() -> None:
    steps = anytime_steps()
    assert [next(steps).weight for _ in range(6)] == [5, 3, 2, 1, 1, 1]


@cache
def _optimal() -> SolveResult:
    return solve(DOMAIN, SMALL, config="seq-opt-lmcut", limits=LIMITS)


def _found(step: Step, bound: int, *, improved: bool) -> StepOutcome:
    """What ``step`` found, judged: SMALL's optimal plan, or nothing (a timeout)."""
    first = _optimal()
    result = first if improved else replace(first, outcome=Outcome.TIMEOUT, plan=())
    return judge_step(DOMAIN, SMALL, step, bound=bound, result=result)


def test_the_schedule_splits_the_budget_and_ends_the_anytime_part_at_a_fruitless_weight_1(
) -> None:
    assert Schedule.of(PlanQuality.IMPROVE, 10, now=100) == Schedule(106, 110)
    assert Schedule.of(PlanQuality.OPTIMAL, 10, now=100) == Schedule(102.5, 110)
    now = [100.0]
    steps = schedule(Schedule.of(PlanQuality.IMPROVE, 10, now=100), clock=lambda: now[0])
    seen: list[tuple[str, float]] = []
    scheduled = advance(steps, None)
    while scheduled is not None:
        step, until = scheduled
        seen.append((step.name, until))
        # Each step improves but the second weight-1 run: that one ends the anytime part.
        ran = _found(step, SMALL_FIRST_COST, improved=len(seen) < 5)
        now[0] += 0.5
        scheduled = advance(steps, ran)
    assert seen == [("lama-wastar-w5", 106), ("lama-wastar-w3", 106), ("lama-wastar-w2", 106),
                    ("lama-wastar-w1", 106), ("lama-wastar-w1", 106), ("astar-lmcut", 110)]


def test_a_step_that_could_not_run_ends_the_anytime_part_and_no_step_runs_without_time(
) -> None:
    now = [0.0]
    steps = schedule(Schedule(anytime_until=1, deadline=2), clock=lambda: now[0])
    assert advance(steps, None) == (Step(StepKind.ANYTIME, 5), 1)
    now[0] = 2 - MIN_STEP_S / 2
    assert advance(steps, None) is None  # the anytime share spent, too little left for A*


def test_each_anytime_step_finds_a_strictly_cheaper_valid_plan_down_to_the_optimum() -> None:
    best, costs = SMALL_FIRST_COST, []
    for step in (Step(StepKind.ANYTIME, w) for w in (5, 3, 2, 1)):
        ran = run_step(DOMAIN, SMALL, step, bound=best, limits=LIMITS)
        if ran.improved:
            assert ran.cost is not None and ran.cost < best
            assert ran.validation is not None and ran.validation.valid
            best = ran.cost
            costs.append(best)
        assert not ran.proven and ran.lower_bound is None  # weighted A* proves nothing
    assert costs and best == SMALL_OPTIMAL_COST, costs


def test_the_optimal_step_proves_the_bound_optimal_or_finds_the_optimum() -> None:
    found = run_step(DOMAIN, SMALL, Step(StepKind.OPTIMAL), bound=SMALL_FIRST_COST, limits=LIMITS)
    assert found.improved and found.proven and found.cost == SMALL_OPTIMAL_COST
    assert found.lower_bound == SMALL_OPTIMAL_COST
    # Nothing costs less than the optimum: the search exhausts the bound, which proves it.
    proof = run_step(DOMAIN, SMALL, Step(StepKind.OPTIMAL), bound=SMALL_OPTIMAL_COST,
                     limits=LIMITS)
    assert proof.result.outcome is Outcome.UNSOLVABLE and not proof.improved
    assert proof.proven and proof.lower_bound == SMALL_OPTIMAL_COST


def test_an_optimal_step_stopped_early_leaves_a_lower_bound_and_no_proof() -> None:
    ran = run_step(DOMAIN, LARGE, Step(StepKind.OPTIMAL), bound=LARGE_FIRST_COST,
                   limits=SolverLimits(time_limit_s=2))
    assert ran.result.outcome is Outcome.TIMEOUT
    assert not ran.proven and not ran.improved
    assert ran.lower_bound is not None and 0 < ran.lower_bound < LARGE_FIRST_COST


def test_an_invalid_plan_improves_nothing_and_proves_nothing() -> None:
    first = solve(DOMAIN, SMALL)
    broken = replace(first, plan=first.plan[1:], cost=1)  # the planner "claims" cost 1
    for step in (Step(StepKind.ANYTIME, 5), Step(StepKind.OPTIMAL)):
        judged = judge_step(DOMAIN, SMALL, step, bound=SMALL_FIRST_COST, result=broken)
        assert judged.validation is not None and not judged.validation.valid
        assert not judged.improved and not judged.proven and judged.lower_bound is None
        assert judged.cost is None


def test_a_plan_of_the_same_cost_is_no_improvement() -> None:
    first = solve(DOMAIN, SMALL)
    assert first.cost == SMALL_FIRST_COST
    claimed = replace(first, cost=SMALL_FIRST_COST - 5)  # what counts is the validator's cost
    for step in (Step(StepKind.ANYTIME, 1), Step(StepKind.OPTIMAL)):
        judged = judge_step(DOMAIN, SMALL, step, bound=SMALL_FIRST_COST, result=claimed)
        assert judged.cost == SMALL_FIRST_COST and not judged.improved
        # An optimal search bounded below this cost cannot have found it: no proof, no bound.
        assert not judged.proven and judged.lower_bound is None


def test_a_background_run_yields_the_cpu_and_its_limits_say_how_much() -> None:
    import os
    import subprocess

    import pytest

    from app.planning.downward.process import lower_priority

    child = subprocess.Popen(["sleep", "5"])
    try:
        before = os.getpriority(os.PRIO_PROCESS, child.pid)
        lower_priority(child.pid, 7)
        assert os.getpriority(os.PRIO_PROCESS, child.pid) == min(before + 7, 19)
    finally:
        child.kill()
        child.wait()
    lower_priority(child.pid, 7)  # gone: nothing to do, nothing raised
    with pytest.raises(ValueError, match="extra_niceness"):
        SolverLimits(extra_niceness=20)
    # A run with it still plans (warm or cold, the component is reniced once it runs).
    ran = run_step(DOMAIN, SMALL, Step(StepKind.ANYTIME, 5), bound=SMALL_FIRST_COST,
                   limits=SolverLimits(time_limit_s=20, extra_niceness=10))
    assert ran.improved
