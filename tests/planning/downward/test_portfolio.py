"""The planner portfolio: components in order inside one budget, the first plan wins."""

from __future__ import annotations

import asyncio
import re
import threading
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from app.outcomes import RoundKind
from app.pipeline import rounds
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.observation import read_observation
from app.pipeline.records import Attempt
from app.planning.domains.spec import DomainSpecError, load_domain
from app.planning.downward import portfolio as portfolio_module
from app.planning.downward.configs import (
    CONFIGS,
    DEFAULT_PORTFOLIO,
    PORTFOLIOS,
    Portfolio,
    PortfolioComponent,
    UnknownPlannerConfigError,
)
from app.planning.downward.portfolio import is_portfolio, solve_portfolio, solve_with
from app.planning.downward.solve import Outcome, SolveResult, SolverLimits
from app.planning.validate.validator import validate_texts

ROOT = Path(__file__).resolve().parents[3]
FLOORTILE = ROOT.parent / "shared" / "bench" / "llmp" / "floortile"
DOMAIN = (ROOT / "domains" / "blocksworld" / "domain.pddl").read_text()
PROBLEM = """(define (problem two) (:domain blocksworld) (:objects a b)
  (:init (arm-empty) (on-table a) (on-table b) (clear a) (clear b)) (:goal (on a b)))"""


def _result(outcome: Outcome, config: str, seconds: float) -> SolveResult:
    plan = ("(pickup a)", "(stack a b)") if outcome is Outcome.SOLVED else ()
    return SolveResult(outcome=outcome, plan=plan, cost=len(plan) or None, config=config,
                       planner_time_s=seconds, translate_time_s=seconds / 2,
                       search_time_s=seconds / 2, exit_code=0, message=f"{outcome} by {config}",
                       stdout="", stderr="")


class _FakeSolve:
    """Stands in for ``solve``: records each component's budget, answers from a script."""

    def __init__(self, answers: dict[str, Outcome]) -> None:
        self.answers = answers
        self.calls: list[tuple[str, float]] = []

    def __call__(self, domain: str, problem: str, *, config: str, limits: SolverLimits,
                 cancel: threading.Event | None = None,
                 on_running: Callable[[], None] | None = None) -> SolveResult:
        self.calls.append((config, limits.time_limit_s))
        if on_running is not None:
            on_running()
        return _result(self.answers[config], config, 0.5)


THREE = Portfolio("three", (PortfolioComponent("lama-first", 1.0),
                            PortfolioComponent("lazy-greedy-ff", 1.0),
                            PortfolioComponent("wastar-ff-add", 2.0)), "a test portfolio")


def test_components_run_in_order_with_their_shares_and_the_first_plan_wins(
        monkeypatch: pytest.MonkeyPatch) -> None:
    fake = _FakeSolve({"lama-first": Outcome.TIMEOUT, "lazy-greedy-ff": Outcome.SOLVED,
                       "wastar-ff-add": Outcome.SOLVED})
    monkeypatch.setattr(portfolio_module, "solve", fake)
    running: list[None] = []
    result = solve_portfolio(DOMAIN, PROBLEM, portfolio=THREE,
                             limits=SolverLimits(time_limit_s=100.0),
                             on_running=lambda: running.append(None))
    assert [config for config, _ in fake.calls] == ["lama-first", "lazy-greedy-ff"]
    assert len(running) == 2  # each component that ran says so
    (_, first), (_, second) = fake.calls
    # A quarter of 100 s, then a third of what is left (the fake returns at once).
    assert first == pytest.approx(25.0, abs=0.5) and second == pytest.approx(100 / 3, abs=0.5)
    assert result.outcome is Outcome.SOLVED and result.config == "three/lazy-greedy-ff"
    assert result.planner_time_s == pytest.approx(1.0) and "lama-first: timeout" in result.message


@pytest.mark.parametrize("outcome", [Outcome.UNSOLVABLE, Outcome.INVALID_INPUT, Outcome.CANCELLED])
def test_a_proof_or_a_cancel_ends_the_portfolio(monkeypatch: pytest.MonkeyPatch,
                                                outcome: Outcome) -> None:
    fake = _FakeSolve({"lama-first": outcome})
    monkeypatch.setattr(portfolio_module, "solve", fake)
    result = solve_portfolio(DOMAIN, PROBLEM, portfolio=THREE)
    assert len(fake.calls) == 1 and result.outcome is outcome


def test_when_every_component_fails_the_last_answer_stands(
        monkeypatch: pytest.MonkeyPatch) -> None:
    fake = _FakeSolve(dict.fromkeys(("lama-first", "lazy-greedy-ff", "wastar-ff-add"),
                                    Outcome.MEMOUT))
    monkeypatch.setattr(portfolio_module, "solve", fake)
    result = solve_portfolio(DOMAIN, PROBLEM, portfolio=THREE)
    assert len(fake.calls) == 3 and result.outcome is Outcome.MEMOUT
    assert result.config == "three/wastar-ff-add" and result.planner_time_s == pytest.approx(1.5)


def test_the_default_portfolio_names_known_configs_and_lama_first_comes_first() -> None:
    chosen = PORTFOLIOS[DEFAULT_PORTFOLIO]
    assert chosen.components[0].config == "lama-first"
    assert all(c.config in CONFIGS and c.share > 0 for c in chosen.components)
    assert is_portfolio(DEFAULT_PORTFOLIO) and not is_portfolio("lama-first")
    with pytest.raises(UnknownPlannerConfigError):
        solve_portfolio(DOMAIN, PROBLEM, portfolio="no-such-portfolio")


def test_solve_with_runs_a_config_or_a_portfolio_for_real() -> None:
    single = solve_with(DOMAIN, PROBLEM, config="wastar-ff-add")
    assert single.outcome is Outcome.SOLVED and single.config == "wastar-ff-add"
    both = solve_with(DOMAIN, PROBLEM, config=DEFAULT_PORTFOLIO)
    assert both.outcome is Outcome.SOLVED and both.config == "portfolio/lama-first"
    assert validate_texts(DOMAIN, PROBLEM, list(both.plan)).valid


@pytest.mark.skipif(not FLOORTILE.is_dir(), reason="benchmark data not present")
def test_the_portfolio_gets_past_lama_first_on_floortile() -> None:
    # p01 is one lama-first cannot solve in a few seconds; the weighted A* component can.
    domain = (FLOORTILE / "domain.pddl").read_text()
    problem = (FLOORTILE / "p01.pddl").read_text()
    result = solve_with(domain, problem, config=DEFAULT_PORTFOLIO,
                        limits=SolverLimits(time_limit_s=30.0))
    assert result.outcome is Outcome.SOLVED, result.message
    assert validate_texts(domain, problem, list(result.plan)).valid


def test_an_attempt_plans_with_a_portfolio_when_its_budget_names_one() -> None:
    from app.config import BUILTIN_DOMAINS_DIR
    from app.pipeline.evaluate import PlannerBudget, evaluate_extraction
    from app.pipeline.records import Attempt, System
    from app.planning.domains.spec import load_domain_dir
    from app.planning.grounding import TaskSource

    spec = load_domain_dir(BUILTIN_DOMAINS_DIR / "blocksworld")
    start = Attempt(system=System.SLOW, round=1, kind="replan", extractor="stored")
    attempt = evaluate_extraction(spec, start, spec.example_extraction.to_json(),
                                  source=TaskSource(spec.example_task),
                                  budget=PlannerBudget(config=DEFAULT_PORTFOLIO))
    assert attempt.succeeded, attempt.failure_message
    assert attempt.solve is not None and attempt.solve.config == "portfolio/lama-first"


def _domain_yaml(planner: str) -> str:
    text = (ROOT / "domains" / "blocksworld" / "domain.yaml").read_text()
    return re.sub(r"^planner:\n(  .*\n)+", planner, text, count=1, flags=re.M)


@pytest.mark.parametrize(
    ("planner", "expected"),
    [
        ("planner:\n  config: lama-first\n", DEFAULT_PORTFOLIO),
        ("planner:\n  config: lama-first\n  portfolio: portfolio\n", DEFAULT_PORTFOLIO),
        # A domain that chose another config keeps it for the re-plan unless it names a portfolio.
        ("planner:\n  config: seq-opt-lmcut\n", None),
        ("planner:\n  config: seq-opt-lmcut\n  portfolio: portfolio\n", DEFAULT_PORTFOLIO),
    ],
)
def test_a_domain_names_the_portfolio_its_re_plan_uses(planner: str, expected: str | None) -> None:
    yaml_text = _domain_yaml(planner)
    assert planner in yaml_text
    assert load_domain(DOMAIN, yaml_text).replan_portfolio == expected


def test_an_unknown_portfolio_is_refused_with_the_known_ones() -> None:
    refusal = re.escape("planner.portfolio 'fastest' is not one of portfolio")
    with pytest.raises(DomainSpecError, match=refusal):
        load_domain(DOMAIN, _domain_yaml("planner:\n  config: lama-first\n  portfolio: fastest\n"))


@pytest.mark.parametrize(
    ("kind", "config"),
    [(RoundKind.REPLAN, DEFAULT_PORTFOLIO), (RoundKind.DETERMINISTIC_REPAIR, None)],
)
async def test_the_slow_re_plan_uses_the_domain_portfolio_and_repairs_its_config(
    monkeypatch: pytest.MonkeyPatch, kind: RoundKind, config: str | None
) -> None:
    seen: list[PlannerBudget] = []

    async def planner_step(*args: Any, budget: PlannerBudget, **kwargs: Any) -> Attempt:
        seen.append(budget)
        return args[2]  # type: ignore[no-any-return]

    monkeypatch.setattr(rounds, "run_planner_step", planner_step)
    monkeypatch.setattr(rounds, "_repeated", lambda *args: None)
    spec = load_domain(DOMAIN, _domain_yaml("planner:\n  config: lama-first\n"))
    history = SimpleNamespace(spec=spec, job=SimpleNamespace(task="t"),
                              observation=read_observation(spec, None),
                              last=None, slow_rounds=0)
    await rounds.run_round(history, kind, llm=None,  # type: ignore[arg-type]
                           planner_slots=asyncio.Semaphore(1),
                           planner_limits=SolverLimits(time_limit_s=500), cancel=threading.Event())
    assert [b.config for b in seen] == [config]
    assert seen[0].limits.time_limit_s == 500
