"""Property-based fuzzing of the HTTP API from its own OpenAPI schema (schemathesis).

One real ``duplex serve`` per backend (the offline rule extractor, no slow model) answers every
operation its live ``/openapi.json`` lists, with inputs schemathesis generates from that schema:
valid ones for every operation, invalid ones wherever the schema constrains something. Two
properties hold for every answer: no 5xx, and every 4xx is an RFC 9457 problem-details body
(``application/problem+json`` with type, title, status, detail and code).

Random ids never name anything, so half the generated cases are steered onto things that exist
(a real job, the built-in ``blocksworld`` domain): that is how fuzzed task texts, observations
and headers reach the pipeline, the store and the job routes instead of stopping at a 404.

The server's budgets are cut so generated inputs stay cheap: planner time limits of 2 s, no
waiting for the slow system, no rate limit that fuzzing could trip. Generated webhook URLs are
pointed at a closed loopback port, so no job ever calls out to a host hypothesis made up.

schemathesis's own pytest plugin (``schemathesis.pytest.from_fixture``) fails under pytest 9.2
(it sets ``Function._nodeid``), so each operation is fuzzed here with ``operation.as_strategy``
under a plain hypothesis ``@given``.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import httpx
import pytest
from conftest import Server
from support.api import (
    P02_TASK,
    PROBLEM_KEYS,
    backend_params,
    launch,
    new_database,
    wait_up,
)

schemathesis = pytest.importorskip("schemathesis")

from hypothesis import HealthCheck, given, settings  # noqa: E402  (after the importorskip)
from hypothesis import strategies as st  # noqa: E402
from schemathesis import GenerationMode  # noqa: E402

from app.main import create_app  # noqa: E402

# Few examples per operation and mode: 21 operation/mode pairs x 20 examples keeps one backend
# near 30 s on two cores while still reaching each operation's invalid-input branches.
MAX_EXAMPLES = 20
# A request that takes longer than this is a finding too (a fuzzed input must not stall a route).
REQUEST_TIMEOUT_S = 20.0
# Port 9 (discard) on loopback: nothing listens, so a webhook delivery fails at once.
DEAD_WEBHOOK = "http://127.0.0.1:9/hook"
KNOWN_DOMAIN = "blocksworld"

SERVER_ENV = {
    "DUPLEX_FAST_PLANNER_TIME_LIMIT_S": "2",
    "DUPLEX_MAX_REQUEST_PLANNER_TIME_LIMIT_S": "2",
    "DUPLEX_SLOW_PLANNER_TIME_LIMIT_S": "2",
    "DUPLEX_MAX_WAIT_S": "0",
    "DUPLEX_MAX_REPAIR_ROUNDS": "1",
    "DUPLEX_RATE_LIMIT_PER_MINUTE": "1000000",
    # DEAD_WEBHOOK is on loopback: allowed, so cases with a webhook get past the 422 to a job.
    "DUPLEX_WEBHOOK_ALLOW": "127.0.0.1",
}

# Valid inputs steered onto real things must get past the 404 at least once: otherwise the fuzz
# never reached what lies behind these routes and proved nothing about it.
MUST_REACH_2XX = {
    ("POST", "/v1/plans"), ("GET", "/v1/jobs/{job_id}"), ("GET", "/v1/jobs/{job_id}/attempts"),
    ("GET", "/v1/domains/{domain_id}"), ("GET", "/v1/jobs"), ("GET", "/v1/domains"),
    ("GET", "/healthz"), ("GET", "/readyz"), ("GET", "/metrics"),
}


@dataclass(frozen=True)
class Target:
    server: Server
    schema: Any
    """The schemathesis schema loaded from the live server's /openapi.json."""
    job_id: str
    """A job that exists (planned and succeeded on the fast path)."""


def _can_be_invalid(operation: dict[str, Any]) -> bool:
    """Whether some input breaks the operation's schema: a body, or a parameter with a type or
    bound. An operation whose only parameters are free strings (a job id, If-None-Match) has no
    invalid input, and hypothesis would report the negative strategy as unsatisfiable."""
    if "requestBody" in operation:
        return True
    free = ({"type": "string"}, {"anyOf": [{"type": "string"}, {"type": "null"}]})
    for parameter in operation.get("parameters", []):
        shape = {k: v for k, v in parameter.get("schema", {}).items() if k != "title"}
        if shape not in free:
            return True
    return False


def _cases() -> list[Any]:
    """(METHOD, path, mode) for every operation, from the app's schema built without a server
    (so the test ids name operations); the test itself fuzzes the live server's schema."""
    cases = []
    for path, item in create_app().openapi()["paths"].items():
        for method, operation in item.items():
            label = f"{method.upper()} {path}"
            cases.append(pytest.param(method.upper(), path, GenerationMode.POSITIVE,
                                      id=f"{label} valid"))
            if _can_be_invalid(operation):
                cases.append(pytest.param(method.upper(), path, GenerationMode.NEGATIVE,
                                          id=f"{label} invalid"))
    return cases


@pytest.fixture(scope="module", params=backend_params())
def target(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
           ) -> Iterator[Target]:
    folder = tmp_path_factory.mktemp(f"fuzz-{request.param}")
    database = new_database(str(request.param), folder, migrate=request.param == "postgres")
    server = wait_up(launch(folder, database, SERVER_ENV))
    try:
        with server.client() as client:
            planned = client.post("/v1/plans", json={"domain": KNOWN_DOMAIN, "task": P02_TASK})
            assert planned.status_code == 200, planned.text
        schema = schemathesis.openapi.from_url(server.url + "/openapi.json")
        yield Target(server, schema, planned.json()["id"])
    finally:
        server.stop()


def _defuse_webhook(body: Any) -> None:
    """Point a generated webhook URL at a closed loopback port (mutates the case body)."""
    options = body.get("options") if isinstance(body, dict) else None
    if isinstance(options, dict) and isinstance(options.get("webhook_url"), str):
        options["webhook_url"] = DEAD_WEBHOOK


def _steer(case: Any, target: Target) -> None:
    """Point the case's ids at things that exist (mutates the case)."""
    parameters = case.path_parameters
    if isinstance(parameters, dict):
        if "job_id" in parameters:
            parameters["job_id"] = target.job_id
        if "domain_id" in parameters:
            parameters["domain_id"] = KNOWN_DOMAIN
    if isinstance(case.body, dict) and "domain" in case.body:
        case.body["domain"] = KNOWN_DOMAIN


def _problem_errors(status: int, content_type: str, text: str) -> list[str]:
    """What is wrong with a 4xx body as an RFC 9457 problem; empty when nothing is."""
    if not content_type.startswith("application/problem+json"):
        return [f"content-type {content_type!r}, not application/problem+json"]
    try:
        body = json.loads(text)
    except ValueError:
        return ["the body is not JSON"]
    if not isinstance(body, dict):
        return ["the body is not a JSON object"]
    errors = [f"no '{key}'" for key in sorted(PROBLEM_KEYS - set(body))]
    if body.get("status") != status:
        errors.append(f"status member {body.get('status')!r} != {status}")
    code = body.get("code")
    if not (isinstance(code, str) and str(body.get("type", "")).endswith("/" + code)):
        errors.append("type does not end with the code")
    if not body.get("title") or not body.get("detail"):
        errors.append("empty title or detail")
    return errors


@pytest.mark.parametrize(("method", "path", "mode"), _cases())
def test_operation_never_answers_5xx_and_every_4xx_is_a_problem(
        target: Target, method: str, path: str, mode: GenerationMode) -> None:
    operation = target.schema.find_operation_by_path(method, path)
    assert operation is not None, f"the live schema lacks {method} {path}"
    statuses: list[int] = []

    @given(case=operation.as_strategy(generation_mode=mode), steer=st.booleans())
    @settings(max_examples=MAX_EXAMPLES, deadline=None, derandomize=True, database=None,
              suppress_health_check=list(HealthCheck))
    def fuzz(case: Any, steer: bool) -> None:
        _defuse_webhook(case.body)
        if steer:
            _steer(case, target)
        response = case.call(base_url=target.server.url, timeout=REQUEST_TIMEOUT_S)
        statuses.append(response.status_code)
        text = response.content.decode("utf-8", "replace")
        where = f"{case.method} {case.formatted_path} -> {response.status_code}: {text[:400]}"
        assert response.status_code < 500, where
        if response.status_code >= 400:
            content_type = response.headers.get("content-type", [""])[0]
            errors = _problem_errors(response.status_code, content_type, text)
            assert not errors, f"{where} ({'; '.join(errors)})"

    fuzz()
    if mode is GenerationMode.POSITIVE and (method, path) in MUST_REACH_2XX:
        assert any(s < 300 for s in statuses), f"no valid input got past 4xx: {sorted(statuses)}"


def test_the_server_is_still_healthy_after_fuzzing(target: Target) -> None:
    # Runs after the fuzzing (file order): the process survived, its database still answers and
    # the job planned before the fuzzing is intact.
    assert target.server.process.poll() is None, target.server.log.read_text()[-3000:]
    with httpx.Client(base_url=target.server.url, timeout=10) as client:
        assert client.get("/healthz").status_code == 200
        ready = client.get("/readyz")
        assert ready.status_code == 200, ready.text
        job = client.get(f"/v1/jobs/{target.job_id}").json()
        assert job["status"] == "succeeded" and job["plan"], job
