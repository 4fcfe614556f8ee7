"""Text that is not valid UTF-8 in a request body is a 422 that says where, on every backend.

A JSON ``"\\ud800"`` escape, or the CESU-8 bytes of one, decodes to a lone UTF-16 surrogate:
not a character, and no encoder (the database's, the planner files', an LLM request's) can
write it. Such a body used to be stored as a job and then fail its first history INSERT: a
500 and a job left ``running`` for good. Real ``duplex serve`` processes over HTTP, on SQLite
and (where one is given) PostgreSQL; the bodies go as the bytes a hostile client sends.
"""

from __future__ import annotations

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
    module_client,
)

from app.api import schemas
from app.config import Settings
from app.main import create_app

BLOCKS_DOMAIN = (ROOT / "domains" / "blocksworld" / "domain.pddl").read_text()
BLOCKS_YAML = (ROOT / "domains" / "blocksworld" / "domain.yaml").read_text()
UPLOAD_YAML = BLOCKS_YAML.replace("id: blocksworld", "id: text-check", 1)
TASK = "b1 is on the table. b1 is clear. The arm is empty. Your goal is to hold b1."

# (path, body, where the bad text is as the client writes it, the pydantic loc below "body")
CASES: list[tuple[str, dict[str, Any], str, list[str]]] = [
    ("/v1/plans", {"domain": "blocksworld", "task": TASK, "observation": "\udfff"},
     "observation", ["observation"]),
    ("/v1/plans", {"domain": "blocksworld", "task": TASK,
                   "observation": {"objects": [{"name": "\ud800"}]}},
     "observation.objects[0].name", ["observation", "objects", "0", "name"]),
    ("/v1/plans", {"domain": "blocksworld", "task": TASK,
                   "observation": {"init": [{"predicate": "clear", "args": ["b1", "x\udc00"]}]}},
     "observation.init[0].args[1]", ["observation", "init", "0", "args", "1"]),
    ("/v1/plans", {"domain": "blocksworld", "task": TASK + " \ud83d"}, "task", ["task"]),
    # A key: the loc and the words show it escaped, as nothing can encode it as it is.
    ("/v1/plans", {"domain": "blocksworld", "task": TASK,
                   "observation": {"rooms": {"kitchen\udfff": {}}}},
     "observation.rooms.kitchen\\udfff", ["observation", "rooms", "kitchen\\udfff"]),
    ("/v1/plans", {"domain": "blocksworld", "task": TASK,
                   "options": {"webhook_url": "https://example.com/\ud800"}},
     "options.webhook_url", ["options", "webhook_url"]),
    ("/v1/domains", {"pddl": BLOCKS_DOMAIN, "yaml": UPLOAD_YAML + "\n# \udfff\n"},
     "yaml", ["yaml"]),
    ("/v1/domains", {"pddl": BLOCKS_DOMAIN + "\n; \ud800\n", "yaml": UPLOAD_YAML},
     "pddl", ["pddl"]),
    ("/v1/domains", {"pddl": BLOCKS_DOMAIN, "example_problem": P02_PROBLEM + "\n; \ud800\n"},
     "example_problem", ["example_problem"]),
    ("/v1/solve", {"domain": "blocksworld", "problem_pddl": P02_PROBLEM + "; \ud800"},
     "problem_pddl", ["problem_pddl"]),
    ("/v1/solve", {"domain_pddl": BLOCKS_DOMAIN + "; \udfff", "problem_pddl": P02_PROBLEM},
     "domain_pddl", ["domain_pddl"]),
    ("/v1/validate", {"domain": "blocksworld", "problem_pddl": P02_PROBLEM,
                      "plan": ["(pick-up b1)", "(stack \udfff b2)"]},
     "plan[1]", ["plan", "1"]),
    ("/v1/validate", {"domain": "blocksworld", "problem_pddl": P02_PROBLEM,
                      "plan": "(pick-up \ud800)"}, "plan", ["plan"]),
]


@pytest.fixture(scope="module", params=backend_params())
def client(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
           ) -> Iterator[httpx.Client]:
    yield from module_client(request, tmp_path_factory, "text")


def _post(client: httpx.Client, path: str, body: bytes) -> httpx.Response:
    return client.post(path, content=body, headers={"content-type": "application/json"})


def _job_ids(client: httpx.Client) -> set[str]:
    return {job["id"] for job in client.get("/v1/jobs", params={"limit": 200}).json()["items"]}


@pytest.mark.parametrize(("path", "body", "where", "loc"), CASES,
                         ids=[f"{c[0]}:{c[2]}" for c in CASES])
def test_a_lone_surrogate_anywhere_in_a_body_is_a_422_naming_where(
    client: httpx.Client, path: str, body: dict[str, Any], where: str, loc: list[str],
) -> None:
    before = _job_ids(client)
    # json.dumps escapes the surrogate as "\udXXX": the bytes on the wire are plain ASCII.
    problem = assert_problem(_post(client, path, json.dumps(body).encode()), 422,
                             "validation_error")
    assert problem["errors"][0]["loc"] == ["body", *loc], problem
    assert problem["errors"][0]["type"] == "invalid_text", problem
    for text in (problem["detail"], problem["errors"][0]["msg"]):
        assert text.startswith(f"{where}: "), problem
        assert "not valid UTF-8" in text and "surrogate U+D" in text, problem
    # Nothing was stored: no job, no domain.
    assert _job_ids(client) == before
    assert client.get("/v1/domains/text-check").status_code == 404
    assert client.get("/healthz").status_code == 200


def test_the_cesu8_bytes_of_a_surrogate_are_refused_like_its_escape(client: httpx.Client
                                                                     ) -> None:
    # The JSON parser decodes these bytes with "surrogatepass": the same lone U+D800.
    raw = b'{"domain": "blocksworld", "task": "b1 \xed\xa0\x80 is on the table"}'
    problem = assert_problem(_post(client, "/v1/plans", raw), 422, "validation_error")
    assert problem["errors"][0]["loc"] == ["body", "task"], problem
    assert "U+D800 at character 3" in problem["detail"], problem
    # Bytes that are no UTF-8 at all are not JSON text: refused before any field is read.
    undecodable = _post(client, "/v1/plans", b'{"domain": "blocksworld", "task": "b1 \xff"}')
    assert "send UTF-8 JSON" in assert_problem(undecodable, 400, "invalid_body")["detail"]


def test_a_surrogate_pair_is_a_character_and_is_planned(client: httpx.Client) -> None:
    # What json.dumps (ensure_ascii) sends for an emoji: a high and a low escape, one character.
    body = json.dumps({"domain": "blocksworld", "task": P02_TASK + " \U0001F916",
                       "observation": "The robot \U0001F916 sees the blocks."})
    assert "\\ud83e\\udd16" in body
    response = _post(client, "/v1/plans", body.encode())
    assert response.status_code in (200, 202), response.text
    job = client.get(f"/v1/jobs/{response.json()['id']}").json()
    assert job["task"].endswith(" \U0001F916")


def test_a_surrogate_in_a_path_or_query_is_no_server_error(client: httpx.Client) -> None:
    # Percent-decoding replaces what is not UTF-8: nothing of it reaches the database.
    for method, path in (("GET", "/v1/jobs/%ED%A0%80"), ("GET", "/v1/domains/%ED%A0%80"),
                         ("DELETE", "/v1/jobs/%ED%A0%80"), ("GET", "/v1/jobs?domain=%ED%A0%80"),
                         ("GET", "/v1/jobs?cursor=%ED%A0%80")):
        response = client.request(method, path)
        assert response.status_code < 500, (path, response.text)


def test_every_request_body_of_the_api_gets_the_text_check() -> None:
    """Each body the API declares is a ``Strict`` model, whose validator does the check: a new
    endpoint cannot leave it out unnoticed."""
    spec = create_app(Settings()).openapi()
    bodies = [operation["requestBody"]["content"]["application/json"]["schema"]["$ref"]
              for path in spec["paths"].values() for operation in path.values()
              if "requestBody" in operation]
    assert len(bodies) >= 4, bodies
    for ref in bodies:
        model = getattr(schemas, ref.rsplit("/", 1)[-1])
        assert issubclass(model, schemas.Strict), ref
