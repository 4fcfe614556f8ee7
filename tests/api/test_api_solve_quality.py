"""``quality`` on ``POST /v1/solve`` over real HTTP (one ``duplex serve`` on SQLite) and on
``duplex solve``: the first plan by default, an optimal one when asked and proven in time, the
first plan with its lower bound when not, within the request's time limit."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from conftest import ROOT
from support.api import assert_problem, serve_sqlite, url_client
from support.blocks import (
    LARGE,
    LARGE_FIRST_COST,
    SMALL,
    SMALL_FIRST_COST,
    SMALL_OPTIMAL_COST,
)

from app.client import DuplexClient

SLACK_S = 2.0
"""What HTTP, stopping the search and a busy machine add to a request's time limit."""


@pytest.fixture(scope="module")
def server_url(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    yield from serve_sqlite(tmp_path_factory.mktemp("quality"),
                            {"DUPLEX_RATE_LIMIT_PER_MINUTE": "100000"})


@pytest.fixture
def client(server_url: str) -> Iterator[httpx.Client]:
    yield from url_client(server_url)


def _solve(client: httpx.Client, problem: str, **extra: object) -> dict[str, object]:
    response = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": problem,
                                              **extra})
    assert response.status_code == 200, response.text
    body: dict[str, object] = response.json()
    return body


def test_first_is_the_default_and_says_so(client: httpx.Client) -> None:
    default = _solve(client, SMALL)
    first = _solve(client, SMALL, quality="first")
    assert default["plan"] == first["plan"] and default["config"] == "lama-first"
    assert default["cost"] == SMALL_FIRST_COST
    assert (default["quality"], default["optimal"], default["lower_bound"]) == ("first", False,
                                                                               None)


def test_optimal_answers_a_shorter_plan_with_its_proof(client: httpx.Client) -> None:
    body = _solve(client, SMALL, quality="optimal")
    assert body["status"] == "solved" and body["config"] == "seq-opt-lmcut"
    assert body["quality"] == "optimal" and body["optimal"] is True
    assert body["lower_bound"] == body["cost"] == SMALL_OPTIMAL_COST
    assert isinstance(body["plan"], list) and len(body["plan"]) == SMALL_OPTIMAL_COST
    assert isinstance(body["plan_words"], list) and len(body["plan_words"]) == SMALL_OPTIMAL_COST
    checked = client.post("/v1/validate", json={"domain": "blocksworld", "problem_pddl": SMALL,
                                                "plan": body["plan"]}).json()
    assert checked["valid"] and checked["cost"] == SMALL_OPTIMAL_COST
    structured = _solve(client, SMALL, quality="optimal", structured=True)["structured_plan"]
    assert isinstance(structured, dict) and structured["cost"] == SMALL_OPTIMAL_COST


def test_the_python_client_asks_for_a_quality(server_url: str) -> None:
    with DuplexClient(server_url) as duplex:
        body = duplex.solve(SMALL, domain="blocksworld", quality="optimal")
    assert body["optimal"] is True and body["cost"] == SMALL_OPTIMAL_COST


def test_optimal_falls_back_to_the_first_plan_within_the_time_limit(
    client: httpx.Client,
) -> None:
    limit = 2.0
    started = time.monotonic()
    body = _solve(client, LARGE, quality="optimal", time_limit=limit)
    took = time.monotonic() - started
    assert took <= limit + SLACK_S, took
    assert body["status"] == "solved" and body["config"] == "lama-first"
    assert body["cost"] == LARGE_FIRST_COST and body["optimal"] is False
    bound = body["lower_bound"]
    assert isinstance(bound, int) and 0 < bound < LARGE_FIRST_COST
    assert "not proven optimal" in str(body["message"])


def test_an_unknown_quality_is_a_422(client: httpx.Client) -> None:
    response = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": SMALL,
                                              "quality": "best"})
    problem = assert_problem(response, 422, "validation_error")
    assert "quality" in json.dumps(problem)


def test_the_cli_flag(tmp_path: Path) -> None:
    problem = tmp_path / "problem.pddl"
    problem.write_text(SMALL, encoding="utf-8")

    def cli(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "app.cli", "solve", "blocksworld",
                               str(problem), *args], cwd=ROOT, text=True, capture_output=True,
                              timeout=120)

    optimal = cli("--quality", "optimal", "--json")
    assert optimal.returncode == 0, optimal.stderr
    data = json.loads(optimal.stdout)
    assert (data["quality"], data["optimal"], data["config"]) == ("optimal", True,
                                                                  "seq-opt-lmcut")
    assert data["lower_bound"] == data["cost"] == len(data["plan"]) == SMALL_OPTIMAL_COST
    first = json.loads(cli("--json").stdout)
    assert (first["quality"], first["optimal"], first["cost"]) == ("first", False,
                                                                   SMALL_FIRST_COST)
    text = cli("--quality", "optimal")
    assert text.stdout.splitlines()[-1].startswith(f"; cost = {SMALL_OPTIMAL_COST} "
                                                   "(seq-opt-lmcut, optimal, ")
    refused = cli("--quality", "best")
    assert refused.returncode == 2 and "invalid choice: 'best'" in refused.stderr
