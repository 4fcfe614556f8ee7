"""An Idempotency-Key names one whole request body: a replay with any other option (webhook,
wait, time limit) is refused with 422 ``idempotency_key_reused``, as another task is, and the
same body however it is spelled still answers with the first job. Real servers over HTTP, on
SQLite and PostgreSQL. The options used to be left out of the comparison: the first job came
back, planned without the webhook or time limit the client now asked for.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from support.api import P02_TASK, assert_problem, backend_params, module_client

FIRST: dict[str, Any] = {"domain": "blocksworld", "task": P02_TASK,
                         "options": {"wait": 0, "time_limit": 5}}


@pytest.fixture(scope="module", params=backend_params())
def client(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
           ) -> Iterator[httpx.Client]:
    yield from module_client(request, tmp_path_factory, "idem")


def _post(client: httpx.Client, key: str, body: dict[str, Any]) -> httpx.Response:
    return client.post("/v1/plans", json=body, headers={"Idempotency-Key": key})


def _first(client: httpx.Client) -> tuple[str, dict[str, Any]]:
    key = "opt-" + uuid.uuid4().hex
    response = _post(client, key, FIRST)
    assert response.status_code == 200 and response.json()["status"] == "succeeded", response.text
    return key, response.json()


def _job_ids(client: httpx.Client) -> set[str]:
    return {job["id"] for job in client.get("/v1/jobs", params={"limit": 200}).json()["items"]}


def _with_options(**options: Any) -> dict[str, Any]:
    return {**FIRST, "options": {**FIRST["options"], **options}}


@pytest.mark.parametrize(("body", "part"), [
    (_with_options(webhook_url="https://example.com/hook"), "options.webhook_url"),
    (_with_options(wait=5), "options.wait"),
    (_with_options(time_limit=7), "options.time_limit"),
    ({**FIRST, "options": {}}, "options.time_limit"),
    ({**FIRST, "observation": "b1 is clear."}, "observation"),
    ({**FIRST, "task": P02_TASK + " Thanks."}, "task"),
], ids=["webhook", "wait", "time-limit", "no-time-limit", "observation", "task"])
def test_a_replay_with_anything_else_in_its_body_is_a_422(
        client: httpx.Client, body: dict[str, Any], part: str) -> None:
    key, first = _first(client)
    before = _job_ids(client)
    problem = assert_problem(_post(client, key, body), 422, "idempotency_key_reused")
    assert problem["type"].endswith("/idempotency_key_reused"), problem
    assert first["id"] in problem["detail"] and part in problem["detail"], problem
    # Nothing new was made, and the first job is as it was (no webhook now, say).
    assert _job_ids(client) == before
    again = client.get(f"/v1/jobs/{first['id']}").json()
    assert again["version"] == first["version"], again


def test_the_same_body_however_written_is_a_replay(client: httpx.Client) -> None:
    key, first = _first(client)
    spellings: list[dict[str, Any]] = [
        FIRST,
        # Key order, a whole number as a float, a default written out: the same request.
        {"options": {"time_limit": 5.0, "wait": 0.0}, "task": P02_TASK, "domain": "blocksworld"},
        _with_options(webhook_url=None),
    ]
    for body in spellings:
        replay = _post(client, key, body)
        assert replay.status_code == 200, replay.text
        assert replay.json()["id"] == first["id"] and replay.json()["idempotent_replay"] is True


def test_a_replay_with_a_boolean_time_limit_is_refused_before_the_key_is_looked_up(
        client: httpx.Client) -> None:
    key, _ = _first(client)
    problem = assert_problem(_post(client, key, _with_options(time_limit=True)), 422,
                             "validation_error")
    assert problem["errors"][0]["loc"] == ["body", "options", "time_limit"], problem
