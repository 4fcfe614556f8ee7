"""Every request body of the API refuses text no store can keep (a NUL, a lone UTF-16 surrogate)
and a boolean given for a number, with a 422 and never a 5xx, on SQLite and PostgreSQL.

One walk over the live server's ``/openapi.json``: each operation with a JSON body must have a
sample here (a new route fails the test until it gets one), each property of its schema must be
in a sample, and every string and key of the samples, nested observations included, gets each
bad character in turn. A NUL in a progress observation used to be a 500 on PostgreSQL (the
diagnostics INSERT), and ``"time_limit": true`` was taken as 1 s.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from conftest import ROOT
from support.api import (
    P02_PROBLEM,
    P02_TASK,
    assert_problem,
    backend_params,
    launch,
    new_database,
    wait_up,
)

from app.api import schemas

BLOCKS_DOMAIN = (ROOT / "domains" / "blocksworld" / "domain.pddl").read_text()
BLOCKS_YAML = (ROOT / "domains" / "blocksworld" / "domain.yaml").read_text()
UPLOAD_YAML = BLOCKS_YAML.replace("id: blocksworld", "id: walk-check", 1)

# Extraction-format facts with a new object: names, types, predicates and arguments to spoil.
OBSERVATION: dict[str, Any] = {
    "objects": [{"name": "q", "type": "object"}],
    "init": [{"predicate": "on-table", "args": ["q"]}],
}
BAD = {"nul": "\x00", "surrogate": "\ud800"}

Path = tuple[str | int, ...]

# A valid body for each operation with one, together holding every property of its schema.
SAMPLES: dict[tuple[str, str], list[dict[str, Any]]] = {
    ("post", "/v1/plans"): [
        {"domain": "blocksworld", "task": P02_TASK, "observation": OBSERVATION,
         "options": {"wait": 0, "time_limit": 5, "webhook_url": "https://example.com/hook",
                     "quality": "improve", "quality_budget_s": 5}},
        {"domain": "blocksworld", "task": P02_TASK, "observation": "b1 is on the table."},
    ],
    ("post", "/v1/jobs/{job_id}/progress"): [
        {"step": 1, "status": "done", "observation": OBSERVATION},
    ],
    ("post", "/v1/jobs/{job_id}/proposal"): [
        {"revision": 1},
    ],
    ("post", "/v1/solve"): [
        {"domain": "blocksworld", "problem_pddl": P02_PROBLEM, "config": "lama-first",
         "time_limit": 5, "quality": "first", "structured": True},
        {"domain_pddl": BLOCKS_DOMAIN, "problem_pddl": P02_PROBLEM},
    ],
    ("post", "/v1/validate"): [
        {"domain": "blocksworld", "problem_pddl": P02_PROBLEM, "plan": ["(pick-up b1)"]},
        {"domain_pddl": BLOCKS_DOMAIN, "problem_pddl": P02_PROBLEM, "plan": "(pick-up b1)\n"},
    ],
    ("post", "/v1/domains"): [
        {"pddl": BLOCKS_DOMAIN, "yaml": UPLOAD_YAML, "public": False},
        {"pddl": BLOCKS_DOMAIN, "id": "my-blocks", "example_problem": P02_PROBLEM},
    ],
    # walk-check is never registered: a body refused for its text never reaches the lookup.
    ("put", "/v1/domains/{domain_id}"): [
        {"pddl": BLOCKS_DOMAIN, "yaml": UPLOAD_YAML},
    ],
}


class Api:
    """A real server, its OpenAPI document, and a succeeded job to report progress on."""

    def __init__(self, client: httpx.Client) -> None:
        self.client = client
        self.spec: dict[str, Any] = client.get("/openapi.json").raise_for_status().json()
        job = client.post("/v1/plans", json={"domain": "blocksworld", "task": P02_TASK})
        self.job: dict[str, Any] = job.raise_for_status().json()
        assert self.job["status"] == "succeeded", self.job

    def operations(self) -> Iterator[tuple[str, str, dict[str, Any]]]:
        """(method, path, body schema) of each operation that takes a JSON body."""
        for path, item in self.spec["paths"].items():
            for method, operation in item.items():
                body = operation.get("requestBody")
                if body is not None:
                    assert set(body["content"]) == {"application/json"}, (method, path)
                    yield method, path, body["content"]["application/json"]["schema"]

    def url(self, path: str) -> str:
        return path.replace("{job_id}", self.job["id"]).replace("{domain_id}", "walk-check")

    def resolved(self, schema: dict[str, Any]) -> dict[str, Any]:
        ref = schema.get("$ref")
        if ref is None:
            return schema
        return self.resolved(self.spec["components"]["schemas"][ref.rsplit("/", 1)[-1]])

    def properties(self, schema: dict[str, Any], path: Path = ()
                   ) -> Iterator[tuple[Path, set[str]]]:
        """Each property of the schema (nested models too), with the JSON types it may be."""
        schema = self.resolved(schema)
        for name, member in schema.get("properties", {}).items():
            options = [self.resolved(m) for m in member.get("anyOf", [member])]
            yield (*path, name), {str(m.get("type")) for m in options}
            for option in options:
                if "properties" in option:
                    yield from self.properties(option, (*path, name))


@pytest.fixture(scope="module", params=backend_params())
def api(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
        ) -> Iterator[Api]:
    folder = tmp_path_factory.mktemp(f"walk-{request.param}")
    server = wait_up(launch(folder, new_database(str(request.param), folder)))
    try:
        with server.client() as client:
            yield Api(client)
    finally:
        server.stop()


def _has(value: Any, path: Path) -> bool:
    for step in path:
        if not isinstance(value, dict) or step not in value:
            return False
        value = value[step]
    return True


def _spots(value: Any, path: Path = ()) -> Iterator[tuple[Path, bool]]:
    """(path, in a key) of every string and dict key in ``value``."""
    if isinstance(value, str):
        yield path, False
    elif isinstance(value, dict):
        for key, child in value.items():
            yield (*path, key), True
            yield from _spots(child, (*path, key))
    elif isinstance(value, list):
        for i, child in enumerate(value):
            yield from _spots(child, (*path, i))


def _spoiled(body: dict[str, Any], path: Path, in_key: bool, new: Any) -> dict[str, Any]:
    """``body`` with the value at ``path`` set to ``new`` (a string: ``new`` put inside it), or
    with that key given ``new`` at its end."""
    spoiled = copy.deepcopy(body)
    parent: Any = spoiled
    for step in path[:-1]:
        parent = parent[step]
    last = path[-1]
    if in_key:
        assert isinstance(last, str)
        parent[last + new] = parent.pop(last)
    elif isinstance(new, str):
        parent[last] = parent[last][:1] + new + parent[last][1:]
    else:
        parent[last] = new
    return spoiled


def _send(api: Api, method: str, path: str, body: dict[str, Any]) -> httpx.Response:
    # json.dumps writes a lone surrogate as its "\udXXX" escape, as a hostile client would.
    return api.client.request(method, api.url(path), content=json.dumps(body).encode(),
                              headers={"content-type": "application/json"})


def _unchanged(api: Api) -> None:
    job = api.client.get(f"/v1/jobs/{api.job['id']}").raise_for_status().json()
    assert (job["version"], job["progress"], job["plan"]) == (
        api.job["version"], None, api.job["plan"])
    assert api.client.get("/v1/domains/walk-check").status_code == 404
    assert api.client.get("/healthz").status_code == 200


def test_every_body_has_a_sample_holding_each_of_its_properties(api: Api) -> None:
    operations = {(method, path): schema for method, path, schema in api.operations()}
    assert set(operations) == set(SAMPLES), "give each operation with a JSON body a sample"
    for (method, path), schema in operations.items():
        model = getattr(schemas, schema["$ref"].rsplit("/", 1)[-1])
        for sample in SAMPLES[method, path]:
            model.model_validate(sample)  # each sample is a valid body
        for prop, _ in api.properties(schema):
            assert any(_has(s, prop) for s in SAMPLES[method, path]), (path, prop)


@pytest.mark.parametrize("bad", list(BAD), ids=list(BAD))
def test_a_bad_character_in_any_string_or_key_of_any_body_is_a_422(api: Api, bad: str) -> None:
    checked = 0
    for method, path, _ in api.operations():
        for sample in SAMPLES[method, path]:
            for spot, in_key in _spots(sample):
                body = _spoiled(sample, spot, in_key, BAD[bad])
                response = _send(api, method, path, body)
                assert response.status_code == 422, (path, spot, in_key, response.text)
                problem = assert_problem(response, 422, "validation_error")
                error = problem["errors"][0]
                assert error["type"] == "invalid_text", (path, spot, problem)
                if not in_key:
                    assert error["loc"] == ["body", *map(str, spot)], (path, spot, problem)
                word = "NUL" if bad == "nul" else "surrogate"
                assert word in error["msg"] and word in problem["detail"], problem
                checked += 1
    assert checked > 60, checked
    _unchanged(api)


def test_a_boolean_for_any_number_of_any_body_is_a_422(api: Api) -> None:
    checked = 0
    for method, path, schema in api.operations():
        for prop, kinds in api.properties(schema):
            if not kinds & {"number", "integer"}:
                continue
            sample = next(s for s in SAMPLES[method, path] if _has(s, prop))
            for flag in (True, False):
                response = _send(api, method, path, _spoiled(sample, prop, False, flag))
                problem = assert_problem(response, 422, "validation_error")
                assert problem["errors"][0]["loc"][:len(prop) + 1] == ["body", *prop], problem
                checked += 1
    # options.wait, options.time_limit and options.quality_budget_s, solve's time_limit,
    # progress's step, the proposal's revision
    assert checked == 12, checked
    _unchanged(api)


def test_time_limit_true_is_not_one_second(api: Api) -> None:
    client = api.client
    plan = client.post("/v1/plans", json={"domain": "blocksworld", "task": P02_TASK,
                                          "options": {"time_limit": True}})
    problem = assert_problem(plan, 422, "validation_error")
    assert problem["errors"][0]["loc"] == ["body", "options", "time_limit"], problem
    solve = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": P02_PROBLEM,
                                           "time_limit": True})
    assert assert_problem(solve, 422, "validation_error")["errors"][0]["loc"] == [
        "body", "time_limit"]
    # A whole number is still a number of seconds.
    solved = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": P02_PROBLEM,
                                            "time_limit": 5})
    assert solved.status_code == 200 and solved.json()["status"] == "solved", solved.text
