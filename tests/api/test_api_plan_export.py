"""A job's plan as JSON, PDDL and a behaviour tree (``GET /v1/jobs/{id}/plan``), ``/v1/solve``'s
structured plan, and ``duplex plan --format``, over real HTTP against a real ``duplex serve`` with
API keys (so tenants are real) and through the real CLI."""

from __future__ import annotations

import subprocess
import sys
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from typing import Any

import httpx
import jsonschema_rs
import pytest
from conftest import ROOT
from support.api import (
    P02_PROBLEM,
    P02_TASK,
    UNREAD_GOAL_TASK,
    Keyed,
    assert_problem,
    backend_params,
    serve_keyed,
)
from support.tasks import LAMPS_DOMAIN, LAMPS_TASK, LAMPS_YAML


@pytest.fixture(scope="module", params=backend_params())
def keyed(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
          ) -> Iterator[Keyed]:
    yield from serve_keyed(request, tmp_path_factory, "plan-export")


@pytest.fixture(scope="module")
def alpha(keyed: Keyed) -> Iterator[httpx.Client]:
    with keyed.client(keyed.alpha) as client:
        yield client


@pytest.fixture(scope="module")
def job(alpha: httpx.Client) -> dict[str, Any]:
    """A blocksworld job the rules extractor and the fast system solved."""
    task = f"Request ref r{uuid.uuid4().hex[:10]}. {P02_TASK}"
    created = alpha.post("/v1/plans", json={"domain": "blocksworld", "task": task})
    assert created.status_code == 200, created.text
    body: dict[str, Any] = created.json()
    assert body["status"] == "succeeded" and body["extractor"] == "rules", body
    return body


def _plan(client: httpx.Client, job_id: str, accept: str | None = None,
          **params: str) -> httpx.Response:
    headers = {"Accept": accept} if accept is not None else {}
    return client.get(f"/v1/jobs/{job_id}/plan", params=params, headers=headers)


def _tree(xml: str) -> ET.Element:
    """The tree itself, not its TreeNodesModel (which declares each node kind once)."""
    tree = ET.fromstring(xml).find("BehaviorTree")
    assert tree is not None, xml
    return tree


def _actions(xml: str) -> list[ET.Element]:
    return list(_tree(xml).iter("Action"))


def test_the_job_links_its_plan(alpha: httpx.Client, job: dict[str, Any]) -> None:
    assert job["links"]["plan"] == f"/v1/jobs/{job['id']}/plan"
    assert alpha.get(f"/v1/jobs/{job['id']}").json()["links"]["plan"] == job["links"]["plan"]


def test_json_is_the_documented_structured_plan(alpha: httpx.Client, job: dict[str, Any]) -> None:
    response = _plan(alpha, job["id"])
    assert response.status_code == 200, response.text
    assert response.headers["content-type"] == "application/json"
    assert "accept" in response.headers["vary"].lower()
    plan = response.json()
    assert [s["pddl"] for s in plan["steps"]] == job["plan"]
    # The plain-words lines are the domain's glossary's, as in the job body.
    assert [s["text"] for s in plan["steps"]] == job["plan_words"]
    assert plan["cost"] == job["cost"] == len(job["plan"]) and plan["unit_cost"] is True
    assert plan["steps"][0]["arguments"][0]["type"]
    # What /docs shows is what is served: the schema in the OpenAPI document, whole.
    spec = alpha.get("/openapi.json").json()
    content = spec["paths"]["/v1/jobs/{job_id}/plan"]["get"]["responses"]["200"]["content"]
    schema = content["application/json"]["schema"]
    assert schema["title"] == "StructuredPlan" and "$defs" not in str(schema)
    assert {"text/plain", "application/x-pddl-plan", "application/xml"} <= set(content)
    jsonschema_rs.validator_for(schema).validate(plan)


def test_pddl_is_a_plan_file_that_validates(alpha: httpx.Client, job: dict[str, Any]) -> None:
    response = _plan(alpha, job["id"], format="pddl")
    assert response.status_code == 200, response.text
    assert response.headers["content-type"] == "text/plain; charset=utf-8"
    lines = response.text.splitlines()
    assert lines[:-1] == job["plan"]
    assert lines[-1] == f"; cost = {len(job['plan'])} (unit cost)"
    (attempt,) = alpha.get(f"/v1/jobs/{job['id']}/attempts").json()["items"]
    verdict = alpha.post("/v1/validate", json={"domain": "blocksworld", "plan": response.text,
                                               "problem_pddl": attempt["revision"]["pddl"]})
    assert verdict.json()["valid"] is True, verdict.text


def test_bt_names_each_step_and_checks_its_preconditions(alpha: httpx.Client,
                                                         job: dict[str, Any]) -> None:
    plain = _plan(alpha, job["id"], format="bt")
    assert plain.status_code == 200, plain.text
    assert plain.headers["content-type"] == "application/xml; charset=utf-8"
    structured = _plan(alpha, job["id"]).json()
    actions = _actions(plain.text)
    assert [a.get("ID") for a in actions] == [s["action"] for s in structured["steps"]]
    for action, step in zip(actions, structured["steps"], strict=True):
        values = [v for k, v in action.attrib.items() if k not in ("ID", "name")]
        assert values == [a["value"] for a in step["arguments"]]
    root = ET.fromstring(plain.text)
    assert root.get("BTCPP_format") == "4" and not list(_tree(plain.text).iter("Condition"))
    model = root.find("TreeNodesModel")
    assert model is not None
    declared = {n.get("ID") for n in model}
    assert {a.get("ID") for a in actions} <= declared

    checked = _tree(_plan(alpha, job["id"], format="bt", checks="true").text)
    conditions = [c.get("name") for c in checked.iter("Condition")]
    expected = [c["pddl"] for s in structured["steps"] for c in s["preconditions"]]
    assert conditions == expected and conditions
    assert [a.get("ID") for a in checked.iter("Action")] == [a.get("ID") for a in actions]


@pytest.mark.parametrize(("accept", "params", "served", "content_type"), [
    ("application/json", {}, "json", "application/json"),
    ("text/plain", {}, "pddl", "text/plain; charset=utf-8"),
    ("application/x-pddl-plan", {}, "pddl", "application/x-pddl-plan; charset=utf-8"),
    ("application/xml", {}, "bt", "application/xml; charset=utf-8"),
    ("text/xml", {}, "bt", "text/xml; charset=utf-8"),
    ("application/xml;q=0.5, text/plain", {}, "pddl", "text/plain; charset=utf-8"),
    ("text/html, */*;q=0.1", {}, "json", "application/json"),  # a browser's: the default
    ("application/xml", {"format": "json"}, "json", "application/json"),  # ?format= wins
    ("text/plain", {"format": "bt"}, "bt", "application/xml; charset=utf-8"),
])
def test_accept_chooses_the_format_unless_format_is_named(
        alpha: httpx.Client, job: dict[str, Any], accept: str, params: dict[str, str],
        served: str, content_type: str) -> None:
    response = _plan(alpha, job["id"], accept, **params)
    assert response.status_code == 200, response.text
    assert response.headers["content-type"] == content_type
    text = response.text
    kind = ("json" if text.startswith("{") else "bt" if text.startswith("<?xml") else
            "pddl" if text.rstrip().endswith("(unit cost)") else "?")
    assert kind == served, text[:200]


def test_refusals_are_problem_details(keyed: Keyed, alpha: httpx.Client,
                                      job: dict[str, Any]) -> None:
    assert_problem(_plan(alpha, "j-does-not-exist"), 404, "not_found")
    bad = assert_problem(_plan(alpha, job["id"], format="yaml"), 422, "validation_error")
    assert bad["errors"][0]["loc"] == ["query", "format"]
    refused = assert_problem(_plan(alpha, job["id"], "image/png"), 406, "not_acceptable")
    assert "application/xml" in refused["detail"]
    # Without a slow model the job with an unread goal ends failed: no plan to export.
    failed = alpha.post("/v1/plans", json={"domain": "blocksworld", "task": UNREAD_GOAL_TASK})
    assert failed.json()["status"] == "failed" and failed.json()["links"]["plan"] is None
    for fmt in ("json", "pddl", "bt"):
        conflict = assert_problem(_plan(alpha, failed.json()["id"], format=fmt), 409, "conflict")
        assert conflict["job_status"] == "failed" and "failed" in conflict["detail"]
    # Another tenant's job is no job at all, in every format.
    with keyed.client(keyed.beta) as beta:
        for fmt in ("json", "pddl", "bt"):
            assert_problem(_plan(beta, job["id"], format=fmt), 404, "not_found")


def test_a_registered_domain_plan_speaks_its_glossary(keyed: Keyed, alpha: httpx.Client) -> None:
    with keyed.client(keyed.admin) as admin:
        registered = admin.post("/v1/domains", json={"pddl": LAMPS_DOMAIN, "yaml": LAMPS_YAML})
        assert registered.status_code in (200, 201), registered.text
    created = alpha.post("/v1/plans", json={"domain": "lamps", "task": LAMPS_TASK}).json()
    assert created["status"] == "succeeded", created
    plan = _plan(alpha, created["id"]).json()
    assert [s["text"] for s in plan["steps"]] == created["plan_words"]
    assert {s["text"] for s in plan["steps"]} == {"switch on l1", "switch on l2"}
    tree = _plan(alpha, created["id"], format="bt").text
    assert {a.get("ID") for a in _actions(tree)} == {"switch-on"}
    # Beta knows no domain 'lamps' and no such job.
    with keyed.client(keyed.beta) as beta:
        assert_problem(_plan(beta, created["id"]), 404, "not_found")


def test_solve_adds_the_structured_plan_only_when_asked(alpha: httpx.Client) -> None:
    body = {"domain": "blocksworld", "problem_pddl": P02_PROBLEM}
    plain = alpha.post("/v1/solve", json=body).json()
    assert "structured_plan" not in plain
    assert list(plain) == ["status", "plan", "plan_words", "cost", "lower_bound", "optimal",
                           "quality", "config", "planner_time_s", "message", "diagnostics"]
    asked = alpha.post("/v1/solve", json={**body, "structured": True}).json()
    assert asked["status"] == "solved" and list(asked)[:-1] == list(plain)
    structured = asked["structured_plan"]
    assert [s["pddl"] for s in structured["steps"]] == asked["plan"]
    assert [s["text"] for s in structured["steps"]] == asked["plan_words"]
    assert structured["cost"] == asked["cost"]


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "app.cli", "plan", "--domain", "blocksworld",
                           *args], cwd=ROOT, text=True, capture_output=True, timeout=120)


def test_cli_prints_the_plan_in_each_format() -> None:
    pddl = _cli("--format", "pddl", P02_TASK)
    assert pddl.returncode == 0, pddl.stderr
    lines = pddl.stdout.splitlines()
    assert lines[-1] == f"; cost = {len(lines) - 1} (unit cost)" and len(lines) > 1
    tree = _cli("--format", "bt", "--checks", P02_TASK)
    assert tree.returncode == 0, tree.stderr
    assert [a.get("ID") for a in _actions(tree.stdout)] == [
        line.strip("()").split()[0] for line in lines[:-1]]
    assert list(_tree(tree.stdout).iter("Condition"))
    # No plan: a one-line error and exit 1; an unknown format: argparse's usage error, exit 2.
    failed = _cli("--format", "json", UNREAD_GOAL_TASK)
    assert failed.returncode == 1 and failed.stdout == ""
    assert failed.stderr.startswith("duplex: error: no plan to print (invalid_extraction)")
    unknown = _cli("--format", "yaml", P02_TASK)
    assert unknown.returncode == 2 and "invalid choice: 'yaml'" in unknown.stderr
