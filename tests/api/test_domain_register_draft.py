"""``POST /v1/domains`` with the PDDL alone: the service drafts the glossary, registers the
domain under the id asked for (or the PDDL's name), and plans a task said in the drafted
templates with the offline extractor. Over real HTTP against a real ``duplex serve``."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from support.api import assert_problem, backend_params, module_client

from app.planning.domains import load_domain
from app.planning.draft import say_task
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import parse_task

ROOT = Path(__file__).resolve().parents[2]
SOKOBAN = ROOT.parent / "shared" / "bench" / "ipc-classical" / "sokoban-sat08-strips"
pytestmark = [
    pytest.mark.timeout(300),
    pytest.mark.skipif(not SOKOBAN.is_dir(), reason="../shared/bench/ipc-classical is absent"),
]


@pytest.fixture(scope="module", params=backend_params())
def client(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
           ) -> Iterator[httpx.Client]:
    yield from module_client(request, tmp_path_factory, "draft")


def _read(name: str) -> str:
    return (SOKOBAN / name).read_text(encoding="utf-8")


def _task(domain: dict[str, Any], problem_file: str) -> str:
    """The problem said in the registered domain's (drafted) templates."""
    spec = load_domain(domain["pddl"], domain["yaml"])
    problem = parse_task(domain["pddl"], _read(problem_file)).problem
    return say_task(spec, Extraction.from_problem(problem))


def _plan(client: httpx.Client, domain_id: str, task: str) -> dict[str, Any]:
    planned = client.post("/v1/plans", json={"domain": domain_id, "task": task,
                                             "options": {"time_limit": 60}})
    assert planned.status_code == 200, planned.text
    body: dict[str, Any] = planned.json()
    return body


def test_a_domain_registers_from_its_pddl_alone_and_plans(client: httpx.Client) -> None:
    created = client.post("/v1/domains", json={"pddl": _read("p01-domain.pddl"),
                                               "id": "my-sokoban"})
    assert created.status_code == 201, created.text
    assert created.headers["location"] == "/v1/domains/my-sokoban"
    domain = client.get("/v1/domains/my-sokoban").raise_for_status().json()
    # The PDDL is named sokoban-sequential: the id asked for is the id all the same.
    assert domain["id"] == "my-sokoban" and "(domain sokoban-sequential)" in domain["pddl"]
    assert domain["example"] is None
    assert domain["predicates"]["at"] == {"arg_types": [["thing"], ["location"]],
                                          "meaning": "{0} is at {1}",
                                          "templates": ["{0} is at {1}"], "drafted": True}
    assert all(p["drafted"] for p in domain["predicates"].values())
    assert "drafted: true" in domain["yaml"]
    job = _plan(client, "my-sokoban", _task(domain, "p02.pddl"))
    assert job["status"] == "succeeded" and job["plan"], job
    # Problems are written for the PDDL's own name, not the id.
    solved = client.post("/v1/solve", json={"domain": "my-sokoban",
                                            "problem_pddl": _read("p01.pddl")})
    assert solved.status_code == 200 and solved.json()["status"] == "solved", solved.text
    assert client.delete("/v1/domains/my-sokoban").status_code == 204


def test_an_example_problem_becomes_the_worked_example(client: httpx.Client) -> None:
    created = client.post("/v1/domains", json={"pddl": _read("p01-domain.pddl"),
                                               "example_problem": _read("p01.pddl")})
    assert created.status_code == 201, created.text
    domain = created.json()
    assert domain["id"] == "sokoban-sequential"  # the PDDL's name, as the default id
    assert domain["example"]["task"].startswith("The directions are dir-down")
    assert {"predicate": "at-goal", "args": ["stone-01"]} in domain["example"]["extraction"]["goal"]
    job = _plan(client, "sokoban-sequential", domain["example"]["task"])
    assert job["status"] == "succeeded" and job["plan"], job
    assert client.delete("/v1/domains/sokoban-sequential").status_code == 204


BLOCKS = (ROOT / "domains" / "blocksworld")


def test_an_on_key_is_the_predicate_on(client: httpx.Client) -> None:
    text = (BLOCKS / "domain.yaml").read_text(encoding="utf-8")
    text = text.replace('  "on":\n', "  on:\n").replace("id: blocksworld", "id: bw-on")
    assert "\n  on:\n" in text
    created = client.post("/v1/domains", json={
        "pddl": (BLOCKS / "domain.pddl").read_text(encoding="utf-8"), "yaml": text})
    assert created.status_code == 201, created.text
    assert created.json()["predicates"]["on"]["templates"][0] == "{0} is on top of {1}"
    job = _plan(client, "bw-on", "b1 is on the table. b2 is on the table. b1 is clear. b2 is "
                "clear. The arm is empty. Your goal is that b1 is on top of b2.")
    assert job["status"] == "succeeded" and job["plan"] == ["(pickup b1)", "(stack b1 b2)"]
    assert client.delete("/v1/domains/bw-on").status_code == 204


def test_refusals_name_the_entry_and_the_fix(client: httpx.Client) -> None:
    pddl = (BLOCKS / "domain.pddl").read_text(encoding="utf-8")
    text = (BLOCKS / "domain.yaml").read_text(encoding="utf-8").replace(
        "id: blocksworld", "id: bw-bad").replace('template: "stack {0} on top of {1}"',
                                                 'template: "stack {0}"')
    problem = assert_problem(client.post("/v1/domains", json={"pddl": pddl, "yaml": text}),
                             422, "invalid_domain")
    assert "action 'stack' template 'stack {0}' does not name {1} (?below)" in problem["detail"]
    assert "e.g. 'stack {0} with {1}'" in problem["detail"]
    mixed = assert_problem(client.post("/v1/domains", json={
        "pddl": pddl, "yaml": text, "example_problem": _read("p01.pddl")}), 422, "invalid_domain")
    assert "with yaml, write the example into its 'example'" in mixed["detail"]
    other = assert_problem(client.post("/v1/domains", json={
        "pddl": pddl, "yaml": (BLOCKS / "domain.yaml").read_text(encoding="utf-8").replace(
            "id: blocksworld", "id: bw-two"), "id": "bw-one"}), 422, "invalid_domain")
    assert "'id' says 'bw-one' but the yaml's id is 'bw-two'" in other["detail"]
    unsolvable = assert_problem(client.post("/v1/domains", json={
        "pddl": _read("p01-domain.pddl"), "id": "soko-or",
        "example_problem": _read("p01.pddl").replace("(:goal (and", "(:goal (or")}),
        422, "goal_not_conjunctive")
    assert "conjunction of facts" in unsolvable["detail"] and unsolvable["connectives"] == ["or"]
    invalid = assert_problem(client.post("/v1/domains", json={
        "pddl": _read("p01-domain.pddl"), "id": "Soko"}), 422, "validation_error")
    assert invalid["errors"][0]["loc"] == ["body", "id"]
    ids = {d["id"] for d in client.get("/v1/domains").json()["items"]}
    assert not ids & {"bw-bad", "bw-one", "bw-two", "soko-or"}
