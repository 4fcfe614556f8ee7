"""Level-3 diagnostics at the planner's edges: ``duplex solve --json`` and ``POST /v1/solve``
answer an unsolvable problem with the analysis, and a timeout with the budget warning."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from conftest import Server

from app.cli import main
from app.planning.diagnose import outcome_diagnostics
from app.planning.downward.solve import Outcome

# Block a has no position at all: neither on the table, on a block, nor held.
STUCK = """(define (problem stuck) (:domain blocksworld)
  (:objects a b)
  (:init (arm-empty) (on-table b) (clear b) (clear a))
  (:goal (on a b)))
"""
SOLVABLE = STUCK.replace("(clear a))", "(clear a) (on-table a))")


def _codes(diagnostics: list[dict[str, Any]]) -> list[str]:
    return [d["code"] for d in diagnostics]


def _cli_solve(tmp_path: Path, capsys: pytest.CaptureFixture[str], problem: str,
               *extra: str) -> dict[str, Any]:
    path = tmp_path / "problem.pddl"
    path.write_text(problem)
    main(["solve", "blocksworld", str(path), "--json", *extra])
    data: dict[str, Any] = json.loads(capsys.readouterr().out)
    return data


def test_cli_solve_json_explains_an_unsolvable_problem(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = _cli_solve(tmp_path, capsys, STUCK)
    assert data["status"] == "unsolvable"
    codes = _codes(data["diagnostics"])
    assert "goal_unreachable" in codes and "invariant_violation" in codes
    goal = next(d for d in data["diagnostics"] if d["code"] == "goal_unreachable")
    assert goal["level"] == 3 and goal["subject"] == ["(on a b)"]
    root = next(d for d in data["diagnostics"] if d["code"] == "missing_initial_facts")
    (suggestion,) = root["suggest"]
    assert suggestion["add"] in {"(on-table a)", "(holding a)"} and suggestion["add"] in root["message"]


def test_cli_solve_json_warns_of_a_timeout_and_says_nothing_when_solved(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    timed_out = _cli_solve(tmp_path, capsys, SOLVABLE, "--time-limit", "0.001")
    assert timed_out["status"] == "timeout"
    assert _codes(timed_out["diagnostics"]) == ["planner_timeout"]
    solved = _cli_solve(tmp_path, capsys, SOLVABLE)
    assert solved["status"] == "solved" and solved["diagnostics"] == []


def test_http_solve_explains_an_unsolvable_problem(server: Server) -> None:
    with server.client() as client:
        response = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": STUCK})
        assert response.status_code == 200, response.text
        body = response.json()
        assert body["status"] == "unsolvable"
        assert "goal_unreachable" in _codes(body["diagnostics"])
        root = next(d for d in body["diagnostics"] if d["code"] == "missing_initial_facts")
        assert root["suggest"] and all(set(s) == {"add"} for s in root["suggest"])
        solved = client.post("/v1/solve", json={"domain": "blocksworld",
                                                "problem_pddl": SOLVABLE}).json()
        assert solved["status"] == "solved" and solved["diagnostics"] == []


@pytest.mark.parametrize("outcome", [Outcome.TIMEOUT, Outcome.MEMOUT])
def test_a_limit_gets_the_budget_warning_not_an_analysis(outcome: Outcome) -> None:
    (warning,) = outcome_diagnostics("(define (domain broken", STUCK, outcome)
    assert warning.code == f"planner_{outcome}" and str(warning.severity) == "warning"


def test_other_outcomes_get_nothing_and_a_bad_text_a_warning() -> None:
    for outcome in (Outcome.SOLVED, Outcome.ERROR, Outcome.INVALID_INPUT, Outcome.CANCELLED):
        assert outcome_diagnostics("(define (domain broken", STUCK, outcome) == ()
    (failed,) = outcome_diagnostics("(define (domain broken", STUCK, Outcome.UNSOLVABLE)
    assert failed.code == "diagnosis_failed"


def test_a_portfolio_is_a_config_at_both_edges(
        server: Server, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # The components run in order; lama-first solves this at once, so it wins.
    cli = _cli_solve(tmp_path, capsys, SOLVABLE, "--config", "portfolio")
    assert cli["status"] == "solved" and cli["config"] == "portfolio/lama-first"
    with server.client() as client:
        body = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": SOLVABLE,
                                              "config": "portfolio"}).json()
        assert body["status"] == "solved" and body["config"] == "portfolio/lama-first"
        refused = client.post("/v1/solve", json={"domain": "blocksworld",
                                                 "problem_pddl": SOLVABLE, "config": "fastest"})
        assert refused.status_code == 400 and "portfolio" in refused.json()["detail"]


def test_a_stored_attempt_keeps_its_root_cause_suggestions(server: Server) -> None:
    # b1 is nowhere (not on the table, on a block, nor held): unsolvable, with a root cause.
    task = ("You have 2 blocks, b1 and b2. b2 is on the table. b1 is clear. b2 is clear. "
            "The arm is empty. Your goal is to have b1 on b2.")
    with server.client() as client:
        job = client.post("/v1/plans", json={"domain": "blocksworld", "task": task}).json()
        assert job["status"] == "failed" and job["failure_reason"] == "unsolvable", job
        (attempt,) = client.get(f"/v1/jobs/{job['id']}/attempts").json()["items"]
        root = next(d for d in attempt["diagnostics"] if d["code"] == "missing_initial_facts")
        assert root["suggest"] and {s["add"] for s in root["suggest"]} & {
            "(on-table b1)", "(holding b1)"}
        # A diagnostic without suggestions has no key (it is never an empty list).
        assert all(d.get("suggest", True) for d in attempt["diagnostics"])
        assert any("suggest" not in d for d in attempt["diagnostics"])
