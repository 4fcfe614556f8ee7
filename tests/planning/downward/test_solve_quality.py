"""Plans by quality, against the real Fast Downward: the first plan, or an optimal one proven within
the time limit with the first plan to fall back on, and the lower bound the log gives."""

from __future__ import annotations

import threading
import time
from dataclasses import replace
from typing import Any

import pytest
from support.blocks import (
    DOMAIN,
    LARGE,
    LARGE_FIRST_COST,
    LARGE_INITIAL_BOUND,
    SMALL,
    SMALL_FIRST_COST,
    SMALL_OPTIMAL_COST,
)
from support.tasks import SWITCHES_DOMAIN, SWITCHES_PROBLEM

from app.planning import quality as quality_module
from app.planning.downward.configs import DEFAULT_CONFIG
from app.planning.downward.portfolio import solve_with
from app.planning.downward.progress import f_bound
from app.planning.downward.solve import Outcome, SolverLimits
from app.planning.quality import (
    DEFAULT_OPTIMAL_CONFIG,
    Quality,
    QualityPlan,
    is_optimal_config,
    plan_configs,
    solve_for_quality,
)
from app.planning.validate import validate_texts

SLACK_S = 1.0
"""What stopping the search, validating and a busy machine may add to the time limit."""

# A conditional effect: LM-cut refuses the task (exit 34), lama-first plans it.

# b1 can never be on itself: the translator proves it before any search.
UNSOLVABLE = """
(define (problem self) (:domain blocksworld)
 (:objects b1 b2)
 (:init (arm-empty) (on-table b1) (clear b1) (on-table b2) (clear b2))
 (:goal (and (on b1 b2) (on b2 b1))))
"""


def _optimal(problem: str, time_limit_s: float = 20.0, **kwargs: Any
             ) -> quality_module.QualityResult:
    return solve_for_quality(DOMAIN, problem, quality=Quality.OPTIMAL, config=DEFAULT_CONFIG,
                             limits=SolverLimits(time_limit_s=time_limit_s), **kwargs)


def test_f_bound_is_the_largest_f_the_search_reported() -> None:
    log = ("[t=0.003934s, 10808 KB] f = 24, 1 evaluated, 0 expanded\n"
           "[t=0.003934s, 10940 KB] Initial heuristic value for lmcut: 24\n"
           "[t=0.007966s, 10940 KB] f = 25, 14 evaluated, 3 expanded\n"
           "[t=0.011691s, 10940 KB] g=5, 29 evaluated, 8 expanded\n"
           "f = 27, 358 evaluated, 108 expanded, 1 reopened\n")
    assert f_bound(log) == 27
    assert f_bound("Translator facts: 240\ng=0, 1 evaluated, 0 expanded\n") is None
    assert f_bound("") is None


def test_plan_configs_put_the_optimal_search_after_a_first_plan() -> None:
    assert plan_configs(Quality.FIRST, "wastar-ff-add") == QualityPlan("wastar-ff-add", None)
    assert plan_configs(Quality.OPTIMAL, "lama-first") == QualityPlan("lama-first",
                                                                      DEFAULT_OPTIMAL_CONFIG)
    assert plan_configs(Quality.OPTIMAL, "portfolio") == QualityPlan("portfolio",
                                                                     DEFAULT_OPTIMAL_CONFIG)
    # An optimal config asked for is the optimal search; the fallback is the default's.
    assert plan_configs(Quality.OPTIMAL, "seq-opt-ipdb") == QualityPlan(DEFAULT_CONFIG,
                                                                        "seq-opt-ipdb")
    assert is_optimal_config("seq-opt-lmcut") and not is_optimal_config("portfolio")
    assert not is_optimal_config("portfolio/lama-first")


def test_first_is_the_configs_first_plan_unchanged() -> None:
    plain = solve_with(DOMAIN, SMALL, config=DEFAULT_CONFIG)
    first = solve_for_quality(DOMAIN, SMALL, quality=Quality.FIRST, config=DEFAULT_CONFIG)
    assert first.result.plan == plain.plan and first.result.cost == SMALL_FIRST_COST
    assert first.result.config == DEFAULT_CONFIG and len(first.runs) == 1
    assert first.optimal is False and first.lower_bound is None


def test_first_with_an_optimal_config_is_proven() -> None:
    first = solve_for_quality(DOMAIN, SMALL, quality=Quality.FIRST, config="seq-opt-lmcut")
    assert first.optimal is True
    assert first.lower_bound == first.result.cost == SMALL_OPTIMAL_COST


def test_optimal_answers_a_shorter_proven_plan() -> None:
    answer = _optimal(SMALL)
    result = answer.result
    assert result.outcome is Outcome.SOLVED and result.config == DEFAULT_OPTIMAL_CONFIG
    assert answer.optimal is True and answer.quality is Quality.OPTIMAL
    assert answer.lower_bound == result.cost == SMALL_OPTIMAL_COST == len(result.plan)
    verdict = validate_texts(DOMAIN, SMALL, list(result.plan))
    assert verdict.valid and verdict.cost == result.cost
    first, second = answer.runs
    assert first.config == DEFAULT_CONFIG and first.cost == SMALL_FIRST_COST > result.cost
    assert result.planner_time_s == pytest.approx(first.planner_time_s + second.planner_time_s)
    assert "optimal" in result.message and f"found cost {SMALL_FIRST_COST} first" in result.message


def test_too_short_a_limit_falls_back_to_the_first_plan_with_a_lower_bound_in_time() -> None:
    limit = 1.5
    started = time.monotonic()
    answer = _optimal(LARGE, time_limit_s=limit)
    took = time.monotonic() - started
    assert took <= limit + SLACK_S, took
    result = answer.result
    assert result.outcome is Outcome.SOLVED and result.config == DEFAULT_CONFIG
    assert result.cost == LARGE_FIRST_COST and answer.optimal is False
    assert validate_texts(DOMAIN, LARGE, list(result.plan)).valid
    assert answer.runs[1].outcome is Outcome.TIMEOUT
    # The optimal search got at least its initial value, and proved no more than is true.
    assert answer.lower_bound is not None
    assert LARGE_INITIAL_BOUND <= answer.lower_bound < LARGE_FIRST_COST
    assert f"no plan costs less than {answer.lower_bound}" in result.message


def test_an_optimal_search_that_cannot_run_leaves_the_first_plan() -> None:
    answer = solve_for_quality(SWITCHES_DOMAIN, SWITCHES_PROBLEM, quality=Quality.OPTIMAL,
                               config=DEFAULT_CONFIG)
    assert answer.result.outcome is Outcome.SOLVED and answer.result.config == DEFAULT_CONFIG
    assert answer.runs[1].outcome is Outcome.INVALID_INPUT
    assert answer.optimal is False and answer.lower_bound is None
    assert "not proven optimal" in answer.result.message


def test_a_proof_of_unsolvability_runs_no_optimal_search() -> None:
    answer = _optimal(UNSOLVABLE)
    assert answer.result.outcome is Outcome.UNSOLVABLE and len(answer.runs) == 1
    assert answer.optimal is False and answer.lower_bound is None


def test_an_optimal_plan_that_fails_validation_is_not_answered(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def tampered(*args: Any, config: str, **kwargs: Any) -> Any:
        found = solve_with(*args, config=config, **kwargs)
        return replace(found, plan=found.plan[:-1]) if config == DEFAULT_OPTIMAL_CONFIG else found

    monkeypatch.setattr(quality_module, "solve_with", tampered)
    answer = _optimal(SMALL)
    assert answer.result.config == DEFAULT_CONFIG and answer.result.cost == SMALL_FIRST_COST
    assert answer.optimal is False and answer.lower_bound is None
    assert "failed validation" in answer.result.message


# lama-first's first plan is already optimal here: unstack, put down, pick up, stack.
SWAP = """
(define (problem swap) (:domain blocksworld)
 (:objects b1 b2)
 (:init (arm-empty) (on-table b1) (on b2 b1) (clear b2))
 (:goal (on b1 b2)))
"""


def _stopped_before_its_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    """The optimal search as if its time ran out just before it wrote its plan: its log kept."""
    def stopped(*args: Any, config: str, **kwargs: Any) -> Any:
        found = solve_with(*args, config=config, **kwargs)
        if config != DEFAULT_OPTIMAL_CONFIG:
            return found
        assert found.outcome is Outcome.SOLVED
        return replace(found, outcome=Outcome.TIMEOUT, plan=(), cost=None, message="timeout")

    monkeypatch.setattr(quality_module, "solve_with", stopped)


def test_a_bound_that_reaches_the_first_plans_cost_proves_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    _stopped_before_its_plan(monkeypatch)
    answer = _optimal(SWAP)
    assert answer.result.config == DEFAULT_CONFIG and answer.result.cost == 4
    assert answer.optimal is True and answer.lower_bound == 4
    assert "optimal: seq-opt-lmcut proved no plan costs less than 4" in answer.result.message


def test_a_bound_below_the_first_plans_cost_proves_nothing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    _stopped_before_its_plan(monkeypatch)
    answer = _optimal(SMALL)
    assert answer.result.cost == SMALL_FIRST_COST and answer.optimal is False
    assert answer.lower_bound == SMALL_OPTIMAL_COST  # its log reached the optimum's layer


def test_a_goal_that_already_holds_is_optimal_without_a_search() -> None:
    holds = SWAP.replace("(:goal (on b1 b2))", "(:goal (on b2 b1))")
    answer = _optimal(holds)
    assert answer.result.outcome is Outcome.SOLVED and answer.result.plan == ()
    assert answer.optimal is True and answer.lower_bound == answer.result.cost == 0
    assert len(answer.runs) == 1
    first = solve_for_quality(DOMAIN, holds, quality=Quality.FIRST, config=DEFAULT_CONFIG)
    assert first.optimal is True and first.lower_bound == 0


def test_a_cancelled_request_runs_nothing() -> None:
    cancel = threading.Event()
    cancel.set()
    answer = _optimal(SMALL, cancel=cancel)
    assert answer.result.outcome is Outcome.CANCELLED and len(answer.runs) == 1
