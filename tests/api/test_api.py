"""The HTTP API over real HTTP against real ``duplex serve`` processes, on SQLite and PostgreSQL.

Two servers per backend, shared by the module: ``plain`` (no LLM at all: the rule-based
extractor, no slow model) and ``slow`` (a scripted slow model at the LLM edge, one worker slot),
which the last test restarts. Authentication, tenants, the loopback rule and rate limits are in
test_api_security.py.
"""

from __future__ import annotations

import json
import os
import threading
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import ROOT, Server
from fakes.fake_llm import FakeLLM, Reply
from support.api import (
    BENCH_DOMAIN,
    FINAL,
    P02_PROBLEM,
    P02_TASK,
    UNREAD_GOAL_EXTRACTION,
    UNREAD_GOAL_TASK,
    Event,
    assert_problem,
    backend_params,
    launch,
    new_databases,
    restart,
    sse_events,
    wait_final,
    wait_status,
    wait_up,
)

from app.api.schemas import AttemptList, JobOut, PlanOut, Problem

# Markers in a task that make the scripted slow model take its time, so a test can watch a job
# while it runs.
PAUSE, HOLD = "Ticket PAUSE.", "Ticket HOLD."
PAUSE_S, HOLD_S = 1.0, 2.5


def _repair_answer(request: dict[str, Any]) -> Reply:
    """The slow model: the right extraction for UNREAD_GOAL_TASK, after a marker's delay."""
    prompt = next((m["content"] for m in reversed(request["messages"]) if m["role"] == "user"), "")
    delay = HOLD_S if HOLD in prompt else PAUSE_S if PAUSE in prompt else 0.0
    return Reply.json({"analysis": "the goal says b1 should be on b2",
                       "extraction": UNREAD_GOAL_EXTRACTION}, delay_s=delay)


@dataclass
class Servers:
    plain: Server
    slow: Server
    slow_dir: Path

    def client(self, which: str = "plain") -> httpx.Client:
        return (self.plain if which == "plain" else self.slow).client()


@pytest.fixture(scope="module", params=backend_params())
def backend(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture(scope="module")
def fake() -> Iterator[FakeLLM]:
    with FakeLLM() as llm:
        llm.set_default(_repair_answer)
        yield llm


@pytest.fixture(scope="module")
def servers(backend: str, fake: FakeLLM, tmp_path_factory: pytest.TempPathFactory
            ) -> Iterator[Servers]:
    base = tmp_path_factory.mktemp(f"api-{backend}")
    migrate = backend == "postgres"  # SQLite, the embedded default, migrates itself
    plain_db, slow_db = new_databases(backend, [base / "plain", base / "slow"], migrate=migrate)
    plain = launch(base / "plain", plain_db)
    slow = launch(base / "slow", slow_db, {"DUPLEX_SLOW_LLM_BASE_URL": fake.url,
                                           "DUPLEX_WORKER_CONCURRENCY": "1"})
    bundle = Servers(plain, slow, base / "slow")
    try:
        wait_up(plain)
        wait_up(slow)
        yield bundle
    finally:
        bundle.plain.stop()
        bundle.slow.stop()


@pytest.fixture
def client(servers: Servers) -> Iterator[httpx.Client]:
    with servers.client() as c:
        yield c


def _plan(client: httpx.Client, task: str, **extra: Any) -> httpx.Response:
    headers = extra.pop("headers", {})
    return client.post("/v1/plans", json={"domain": "blocksworld", "task": task, **extra},
                       headers=headers)


def _tagged(task: str) -> str:
    """The task with a sentence the extractor ignores, so each test's jobs are its own. It
    comes first: in the goal part, a sentence the extractor cannot read fails the task."""
    return f"Request ref r{uuid.uuid4().hex[:10]}. {task}"


# --- health ----------------------------------------------------------------------------------


def test_healthz_and_readyz(client: httpx.Client) -> None:
    health = client.get("/healthz")
    assert health.status_code == 200 and health.json()["status"] == "ok"
    ready = client.get("/readyz")
    assert ready.status_code == 200, ready.text
    body = ready.json()
    assert body["status"] == "ready"
    assert body["checks"] | {"queue_kind": "in-process"} == {
        "database": "ok", "queue": "ok", "planner": "ok", "queue_kind": "in-process"}
    assert health.headers["x-request-id"] != ready.headers["x-request-id"]
    assert client.get("/healthz", headers={"X-Request-ID": "abc-1"}).headers["x-request-id"] == "abc-1"


def test_metrics_count_requests_planner_runs_and_jobs(client: httpx.Client) -> None:
    before = client.get("/metrics")
    assert before.status_code == 200
    assert before.headers["content-type"].startswith("text/plain")
    solved = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": P02_PROBLEM})
    assert solved.status_code == 200
    assert _plan(client, _tagged(P02_TASK)).status_code == 200
    text = client.get("/metrics").text

    def value(series: str) -> float:
        for line in text.splitlines():
            if line.startswith(series + " "):
                return float(line.rsplit(" ", 1)[1])
        raise AssertionError(f"no series {series} in:\n{text}")

    assert value('duplex_http_requests_total{method="POST",path="/v1/solve",status="200"}') >= 1
    assert value('duplex_planner_seconds_count{endpoint="solve"}') >= 1
    assert value('duplex_fast_outcomes_total{outcome="succeeded"}') >= 1
    assert value("duplex_jobs_succeeded") >= 1
    assert "# TYPE duplex_http_request_seconds histogram" in text


def test_docs_and_openapi(client: httpx.Client) -> None:
    assert client.get("/docs").status_code == 200
    spec = client.get("/openapi.json").json()
    paths = spec["paths"]
    for path in ("/v1/plans", "/v1/jobs", "/v1/jobs/{job_id}", "/v1/jobs/{job_id}/attempts",
                 "/v1/jobs/{job_id}/events", "/v1/jobs/{job_id}/plan", "/v1/jobs/{job_id}/progress",
                 "/v1/solve",
                 "/v1/validate", "/v1/domains", "/v1/domains/{domain_id}", "/healthz", "/readyz",
                 "/metrics"):
        assert path in paths

    def named(path: str, method: str, status: str = "200") -> str:
        content = paths[path][method]["responses"][status]["content"]
        return str(content["application/json"]["schema"]["$ref"]).rsplit("/", 1)[-1]

    assert named("/v1/jobs/{job_id}", "get") == "JobOut"
    assert named("/v1/plans", "post") == named("/v1/plans", "post", "202") == "PlanOut"
    assert named("/v1/jobs/{job_id}/attempts", "get") == "AttemptList"
    assert named("/v1/jobs", "get") == "JobPage"
    assert named("/v1/jobs/{job_id}", "get", "4XX") == "Problem"
    schemas = spec["components"]["schemas"]
    assert schemas["AttemptList"]["properties"]["items"]["items"]["$ref"].endswith("/AttemptOut")
    # The documented fields are the served ones, in the same order.
    assert list(schemas["JobOut"]["properties"]) == list(JOB_KEYS)
    assert list(schemas["AttemptOut"]["properties"]) == list(ATTEMPT_KEYS)
    assert set(schemas["JobOut"]["required"]) == set(JOB_KEYS)


JOB_KEYS = ("id", "status", "system", "domain", "domain_version", "task", "failure_reason",
            "failure_message", "repair_skipped", "plan", "plan_words", "cost", "lower_bound",
            "optimal", "plan_revision", "improvement", "proposed_plan", "planner_config",
            "corroborated", "rounds_used", "attempts", "cancel_requested", "progress", "version",
            "created_at", "updated_at", "started_at", "finished_at", "links")
"""A job's body, every key always there (null when it has no value), in this order."""
ATTEMPT_KEYS = ("id", "seq", "system", "round", "kind", "extractor", "model", "outcome",
                "failure_reason", "failure_message", "plan_words", "extraction",
                "checked_extraction", "planner_outcome", "planner_output", "plan", "validation",
                "timings", "corroboration", "started_at", "finished_at", "revision", "llm_calls",
                "diagnostics")


def test_bodies_keep_their_keys_and_match_their_schemas(client: httpx.Client) -> None:
    key = "keys-" + uuid.uuid4().hex
    fresh = _plan(client, _tagged(P02_TASK), headers={"Idempotency-Key": key})
    job = fresh.json()
    assert tuple(job) == (*JOB_KEYS, "extractor", "fast"), list(job)
    assert list(job["fast"]) == ["succeeded", "failure_reason", "failure_message", "timings",
                                 "diagnostics"]
    assert list(job["links"]) == ["self", "attempts", "events", "plan"]
    assert job["links"]["plan"] == f"/v1/jobs/{job['id']}/plan"  # null until it succeeded
    # Nulls are values, not missing keys.
    assert job["failure_reason"] is None and job["fast"]["failure_reason"] is None
    replay = _plan(client, job["task"], headers={"Idempotency-Key": key}).json()
    assert tuple(replay) == (*JOB_KEYS, "idempotent_replay")
    failed = _plan(client, _tagged(UNREAD_GOAL_TASK)).json()
    assert tuple(failed) == (*JOB_KEYS, "extractor", "fast") and failed["plan"] is None
    assert failed["links"]["plan"] is None
    assert failed["fast"]["diagnostics"], failed
    for job_id in (job["id"], failed["id"]):
        stored = client.get(f"/v1/jobs/{job_id}").json()
        assert tuple(stored) == JOB_KEYS
        attempts = client.get(f"/v1/jobs/{job_id}/attempts").json()
        assert list(attempts) == ["job_id", "items"]
        assert [tuple(a) for a in attempts["items"]] == [ATTEMPT_KEYS]
        # The response models describe the bodies exactly: nothing added, dropped or changed.
        assert JobOut.model_validate(stored).model_dump(mode="json") == stored
        assert AttemptList.model_validate(attempts).model_dump(mode="json") == attempts
    revision = client.get(f"/v1/jobs/{job['id']}/attempts").json()["items"][0]["revision"]
    assert list(revision) == ["id", "seq", "parent_id", "source", "round", "pddl", "sha256"]
    listed = client.get("/v1/jobs", params={"limit": 2}).json()
    assert list(listed) == ["items", "next_cursor"]
    assert all(tuple(j) == JOB_KEYS and j["attempts"] is None for j in listed["items"])
    assert PlanOut.model_validate(job).model_dump(mode="json", exclude_unset=True) == job
    missing = client.get("/v1/jobs/no-such-job").json()
    assert Problem.model_validate(missing).model_dump(mode="json", exclude_unset=True) == missing


# --- POST /v1/plans --------------------------------------------------------------------------


def test_plan_fast_success_is_200_with_a_plan_valid_on_the_ground_truth(client: httpx.Client
                                                                        ) -> None:
    response = _plan(client, P02_TASK)
    assert response.status_code == 200, response.text
    job = response.json()
    assert job["status"] == "succeeded" and job["system"] == "fast"
    assert job["extractor"] == "rules" and job["fast"]["succeeded"] is True
    assert job["plan"] and len(job["plan_words"]) == len(job["plan"])
    assert all(step.startswith("(") for step in job["plan"])
    assert not any(word.startswith("(") for word in job["plan_words"])
    assert job["cost"] == len(job["plan"]) and job["planner_config"] == "lama-first"
    assert response.headers["location"] == f"/v1/jobs/{job['id']}"
    assert response.headers["etag"] == f'W/"{job["id"]}-{job["version"]}"'
    # The plan is checked on the benchmark's own ground-truth texts, not on our extraction.
    verdict = client.post("/v1/validate", json={"domain_pddl": BENCH_DOMAIN,
                                                "problem_pddl": P02_PROBLEM, "plan": job["plan"]})
    assert verdict.status_code == 200 and verdict.json()["valid"] is True, verdict.text

    stored = client.get(f"/v1/jobs/{job['id']}").json()
    assert stored["plan"] == job["plan"] and stored["status"] == "succeeded"
    attempts = client.get(f"/v1/jobs/{job['id']}/attempts").json()["items"]
    assert [(a["kind"], a["outcome"]) for a in attempts] == [("fast", "succeeded")]
    assert attempts[0]["plan"] == job["plan"]
    assert "(:domain blocksworld)" in attempts[0]["revision"]["pddl"]
    assert attempts[0]["validation"]["valid"] is True


def test_plan_fast_failure_without_a_slow_model_is_answered_at_once(client: httpx.Client
                                                                    ) -> None:
    task = _tagged(UNREAD_GOAL_TASK)
    response = _plan(client, task)
    # No repair can run here: the final job comes back at once, with the real reason.
    assert response.status_code == 200, response.text
    job = response.json()
    assert job["status"] == "failed" and job["system"] == "fast" and job["rounds_used"] == 0
    assert response.headers["location"] == f"/v1/jobs/{job['id']}" == job["links"]["self"]
    assert job["fast"]["succeeded"] is False
    assert job["fast"]["failure_reason"] == job["failure_reason"] == "invalid_extraction"
    assert job["failure_message"] == job["fast"]["failure_message"] != ""
    assert "DUPLEX_SLOW_LLM_BASE_URL" in job["repair_skipped"]
    assert any(d["code"] == "empty_goal" for d in job["fast"]["diagnostics"])
    assert job["plan"] is None and job["attempts"] == 1
    assert client.get(f"/v1/jobs/{job['id']}").json() == {
        k: v for k, v in job.items() if k not in ("extractor", "fast")}
    attempts = client.get(f"/v1/jobs/{job['id']}/attempts").json()["items"]
    assert [(a["seq"], a["system"], a["failure_reason"]) for a in attempts] == [
        (1, "fast", "invalid_extraction")]


def test_plan_wait_returns_the_final_state(servers: Servers) -> None:
    started = time.monotonic()
    with servers.client("slow") as client:
        response = _plan(client, _tagged(UNREAD_GOAL_TASK), options={"wait": 20})
    assert response.status_code == 200, response.text
    assert response.json()["status"] == "succeeded" and response.json()["system"] == "slow"
    assert time.monotonic() - started < 15


def test_idempotency_key_gives_one_job(client: httpx.Client, servers: Servers) -> None:
    task = _tagged(P02_TASK)
    first = _plan(client, task, headers={"Idempotency-Key": "k-" + task[12:24]})
    again = _plan(client, task, headers={"Idempotency-Key": "k-" + task[12:24]})
    assert first.status_code == again.status_code == 200
    assert again.json()["id"] == first.json()["id"]
    assert again.json()["idempotent_replay"] is True and "idempotent_replay" not in first.json()
    # The same key with another task is a client error, not a replay of someone else's plan.
    reused = _plan(client, P02_TASK, headers={"Idempotency-Key": "k-" + task[12:24]})
    assert first.json()["id"] in assert_problem(reused, 422, "idempotency_key_reused")["detail"]

    # Two retries racing each other still make one job.
    racing_task = _tagged(UNREAD_GOAL_TASK)
    ids: list[str] = []

    def post() -> None:
        with servers.client() as c:
            r = _plan(c, racing_task, headers={"Idempotency-Key": "race-" + racing_task[12:24]})
            assert r.status_code in (200, 202), r.text
            ids.append(r.json()["id"])

    threads = [threading.Thread(target=post) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert len(ids) == 3 and len(set(ids)) == 1
    listed = client.get("/v1/jobs", params={"limit": 200}).json()["items"]
    assert [j["id"] for j in listed if j["task"] == task] == [first.json()["id"]]
    assert [j["id"] for j in listed if j["task"] == racing_task] == ids[:1]
    wait_final(client, ids[0])


def test_job_polling_with_etag_answers_304(servers: Servers) -> None:
    # The slow server: there the job moves on after the 202.
    with servers.client("slow") as client:
        response = _plan(client, _tagged(UNREAD_GOAL_TASK))
        assert response.status_code == 202, response.text
        job_id, tag = response.json()["id"], response.headers["etag"]
        final = wait_final(client, job_id)
        current = client.get(f"/v1/jobs/{job_id}")
        assert current.headers["etag"] != tag  # the job moved on since the 202
        assert current.json()["version"] == final["version"] > response.json()["version"]
        stale = client.get(f"/v1/jobs/{job_id}", headers={"If-None-Match": tag})
        assert stale.status_code == 200 and stale.json()["status"] == "succeeded"
        fresh = client.get(f"/v1/jobs/{job_id}", headers={"If-None-Match": current.headers["etag"]})
        assert fresh.status_code == 304 and fresh.content == b""
        assert fresh.headers["etag"] == current.headers["etag"]
        listed = client.get(f"/v1/jobs/{job_id}", headers={"If-None-Match": f'"x", {tag}, *'})
        assert listed.status_code == 304


def test_events_stream_until_the_job_is_final(client: httpx.Client) -> None:
    response = _plan(client, _tagged(UNREAD_GOAL_TASK))
    job_id = response.json()["id"]
    events = list(sse_events(client, f"/v1/jobs/{job_id}/events"))
    _check_stream(events, job_id)
    # Answered final at once (no slow model): the stream is the history, then the end.
    assert events[-2].data["failure_reason"] == "invalid_extraction"
    assert "DUPLEX_SLOW_LLM_BASE_URL" in events[-2].data["repair_skipped"]
    # A final job's stream replays its history and ends at once.
    replay = list(sse_events(client, f"/v1/jobs/{job_id}/events"))
    assert [e.event for e in replay] == (["attempt"] * len(_attempts(events)) + ["status", "end"])
    assert [e.data for e in _attempts(replay)] == [e.data for e in _attempts(events)]


def _attempts(events: list[Event]) -> list[Event]:
    return [e for e in events if e.event == "attempt"]


def _check_stream(events: list[Event], job_id: str) -> None:
    kinds = [e.event for e in events]
    assert kinds[-1] == "end" and kinds[-2] == "status", kinds
    assert events[-1].data["status"] == events[-2].data["status"] in FINAL
    statuses = [e.data for e in events if e.event == "status"]
    assert all(s["id"] == job_id for s in statuses)
    versions = [s["version"] for s in statuses]
    assert versions == sorted(set(versions))
    seqs = [e.data["seq"] for e in _attempts(events)]
    assert seqs == list(range(1, len(seqs) + 1)) and seqs
    assert statuses[-1]["attempts"] == len(seqs)
    assert all(e.id == f"{job_id}-a{e.data['seq']}" for e in _attempts(events))


def test_cancel_a_final_job_leaves_it_unchanged(client: httpx.Client) -> None:
    job = _plan(client, _tagged(P02_TASK)).json()
    assert job["status"] == "succeeded"
    response = client.delete(f"/v1/jobs/{job['id']}")
    assert response.status_code == 200, response.text
    after = response.json()
    assert after["status"] == "succeeded" and after["plan"] == job["plan"]
    assert after["version"] == job["version"] and after["cancel_requested"] is False
    assert client.get(f"/v1/jobs/{job['id']}").json()["status"] == "succeeded"


def test_list_jobs_filters_and_pages(client: httpx.Client) -> None:
    failed_id = _plan(client, _tagged(UNREAD_GOAL_TASK), options={"wait": 20}).json()["id"]
    ids = [_plan(client, _tagged(P02_TASK)).json()["id"] for _ in range(3)]
    first = client.get("/v1/jobs", params={"limit": 2}).json()
    assert [j["id"] for j in first["items"]] == ids[::-1][:2]  # newest first
    assert first["next_cursor"]
    second = client.get("/v1/jobs", params={"limit": 2, "cursor": first["next_cursor"]}).json()
    assert second["items"][0]["id"] == ids[0]
    failed = client.get("/v1/jobs", params={"status": "failed", "limit": 200}).json()["items"]
    assert failed_id in {j["id"] for j in failed}
    assert all(j["status"] == "failed" for j in failed)
    assert not set(ids) & {j["id"] for j in failed}
    other = client.get("/v1/jobs", params={"domain": "grippers"}).json()
    assert other == {"items": [], "next_cursor": None}
    assert_problem(client.get("/v1/jobs", params={"status": "lost"}), 422, "validation_error")
    assert_problem(client.get("/v1/jobs", params={"cursor": "not-a-cursor"}), 400)


# --- limits and error bodies -----------------------------------------------------------------


def test_task_longer_than_the_limit_is_413(client: httpx.Client, servers: Servers) -> None:
    limit = 200_000  # the default DUPLEX_MAX_TASK_CHARS
    body = assert_problem(_plan(client, "b1 is clear. " * (limit // 13 + 1)), 413,
                          "payload_too_large")
    assert str(limit) in body["detail"]


def test_a_task_as_large_as_a_real_problem_is_taken_under_the_default_limit(
        client: httpx.Client) -> None:
    # 118 KB: a large IPC nomystery problem said fact by fact was a 413 under the old 20 000.
    task = "b1 is clear. " * 9_100
    assert len(task) > 118_000
    answer = _plan(client, task)
    assert answer.status_code != 413, answer.text
    job = client.get(f"/v1/jobs/{answer.json()['id']}").json()
    assert len(job["task"]) == len(task)


def test_body_larger_than_the_limit_is_413(client: httpx.Client) -> None:
    limit = 2_000_000  # the default DUPLEX_MAX_BODY_BYTES
    # Under every field limit but over the body limit: read in full, this would be a 404.
    big = json.dumps({"domain": "no-such-domain", "problem_pddl": "x",
                      "plan": "(noop)\n" * (limit // 7 + 1)}).encode()
    assert len(big) > limit
    sized = client.post("/v1/validate", content=big, headers={"content-type": "application/json"})
    assert str(limit) in assert_problem(sized, 413, "payload_too_large")["detail"]

    def chunks() -> Iterator[bytes]:  # no Content-Length: the server must count the bytes
        for start in range(0, len(big), 65536):
            yield big[start:start + 65536]

    chunked = client.post("/v1/validate", content=chunks(),
                          headers={"content-type": "application/json"})
    assert "content-length" not in chunked.request.headers
    assert str(limit) in assert_problem(chunked, 413, "payload_too_large")["detail"]
    assert client.get("/healthz").status_code == 200  # the connection pool still works
    small = client.post("/v1/validate", json={"domain": "no-such-domain", "problem_pddl": "x",
                                              "plan": "(noop)\n" * 100})
    assert_problem(small, 404, "unknown_domain")


@pytest.mark.parametrize(("method", "path", "body", "status", "code"), [
    ("POST", "/v1/plans", {"domain": "no-such-domain", "task": "x"}, 404, "unknown_domain"),
    ("POST", "/v1/plans", b'{"domain": "blocksworld", "task": ', 422, "validation_error"),
    ("POST", "/v1/plans", {"domain": "blocksworld"}, 422, "validation_error"),
    ("POST", "/v1/plans", {"domain": "blocksworld", "task": "x", "colour": 1}, 422,
     "validation_error"),
    ("POST", "/v1/plans", {"domain": "blocksworld", "task": "x", "options": {"wait": -1}}, 422,
     "validation_error"),
    ("GET", "/v1/no-such-route", None, 404, "not_found"),
    ("PUT", "/v1/plans", None, 405, "method_not_allowed"),
    ("GET", "/v1/jobs/no-such-job", None, 404, "not_found"),
    ("GET", "/v1/jobs/no-such-job/attempts", None, 404, "not_found"),
    ("GET", "/v1/jobs/no-such-job/events", None, 404, "not_found"),
    ("DELETE", "/v1/jobs/no-such-job", None, 404, "not_found"),
    ("GET", "/v1/domains/no-such-domain", None, 404, "not_found"),
    ("DELETE", "/v1/domains/blocksworld", None, 409, "conflict"),
    ("DELETE", "/v1/domains/no-such-domain", None, 404, "not_found"),
    ("POST", "/v1/solve", {"problem_pddl": P02_PROBLEM}, 400, "bad_request"),
    ("POST", "/v1/solve", {"domain": "blocksworld", "problem_pddl": P02_PROBLEM,
                           "config": "no-such-config"}, 400, "bad_request"),
    ("POST", "/v1/solve", {"domain": "nope", "problem_pddl": P02_PROBLEM}, 404, "unknown_domain"),
    ("POST", "/v1/validate", {"domain": "blocksworld", "problem_pddl": P02_PROBLEM}, 422,
     "validation_error"),
])
def test_errors_are_problem_details(client: httpx.Client, method: str, path: str,
                                    body: dict[str, Any] | bytes | None, status: int,
                                    code: str) -> None:
    if isinstance(body, bytes):
        response = client.request(method, path, content=body,
                                  headers={"content-type": "application/json"})
    else:
        response = client.request(method, path, json=body)
    problem = assert_problem(response, status, code)
    assert problem["instance"] == path


# --- /v1/solve and /v1/validate --------------------------------------------------------------


def test_solve_by_domain_id_rewrites_the_domain_name(client: httpx.Client) -> None:
    assert "(:domain blocksworld-4ops)" in P02_PROBLEM
    response = client.post("/v1/solve", json={"domain": "blocksworld", "problem_pddl": P02_PROBLEM})
    assert response.status_code == 200, response.text
    body = response.json()
    assert body["status"] == "solved" and body["config"] == "lama-first"
    assert body["cost"] == len(body["plan"]) and len(body["plan_words"]) == len(body["plan"])
    (warning,) = body["diagnostics"]
    assert warning["code"] == "domain_name_rewritten" and warning["severity"] == "warning"
    assert "blocksworld-4ops" in warning["message"] and "(:domain blocksworld)" in warning["message"]
    verdict = client.post("/v1/validate", json={"domain_pddl": BENCH_DOMAIN,
                                                "problem_pddl": P02_PROBLEM, "plan": body["plan"]})
    assert verdict.json()["valid"] is True


def test_solve_with_domain_text(client: httpx.Client) -> None:
    same = client.post("/v1/solve", json={"domain_pddl": BENCH_DOMAIN, "problem_pddl": P02_PROBLEM})
    assert same.status_code == 200 and same.json()["status"] == "solved"
    assert same.json()["plan_words"] is None and same.json()["diagnostics"] == []
    renamed = P02_PROBLEM.replace("(:domain blocksworld-4ops)", "(:domain towers)")
    mismatch = client.post("/v1/solve", json={"domain_pddl": BENCH_DOMAIN, "problem_pddl": renamed})
    detail = assert_problem(mismatch, 422, "domain_mismatch")["detail"]
    assert "towers" in detail and "blocksworld-4ops" in detail
    both = client.post("/v1/solve", json={"domain": "blocksworld", "domain_pddl": BENCH_DOMAIN,
                                          "problem_pddl": P02_PROBLEM})
    assert_problem(both, 400, "bad_request")
    broken = client.post("/v1/solve", json={"domain_pddl": "(define (domain", "problem_pddl": "x"})
    assert_problem(broken, 422)


def test_validate_valid_and_invalid_plans(client: httpx.Client) -> None:
    plan = client.post("/v1/solve", json={"domain": "blocksworld",
                                          "problem_pddl": P02_PROBLEM}).json()["plan"]
    ok = client.post("/v1/validate", json={"domain": "blocksworld", "problem_pddl": P02_PROBLEM,
                                           "plan": plan}).json()
    assert ok["valid"] is True and ok["failed_step"] is None and ok["steps"] == len(plan)
    assert ok["cost"] == len(plan) and ok["explanation"] is None
    as_text = client.post("/v1/validate", json={"domain": "blocksworld",
                                                "problem_pddl": P02_PROBLEM,
                                                "plan": "\n".join(plan) + "\n; cost = 6\n"})
    assert as_text.json()["valid"] is True
    assert ok["plan_form"] == "list" and as_text.json()["plan_form"] == "plain"
    # Temporal planners' lines, read in start-time order as VAL does.
    timed = "\n".join(f"{i}.000: {step} [1.000]" for i, step in enumerate(plan))
    stamped = client.post("/v1/validate", json={"domain": "blocksworld",
                                                "problem_pddl": P02_PROBLEM, "plan": timed}).json()
    assert stamped["valid"] is True and stamped["plan_form"] == "timestamped"

    # In p02 only b1 is clear: picking up b2 first breaks a precondition at step 1.
    bad = client.post("/v1/validate", json={"domain": "blocksworld", "problem_pddl": P02_PROBLEM,
                                            "plan": ["(pickup b2)", *plan]}).json()
    assert bad["valid"] is False and bad["failed_step"] == 1
    assert bad["unsatisfied"] == ["(clear b2)"]
    assert bad["explanation"] == "step 1 fails: b2 is not clear"

    short = client.post("/v1/validate", json={"domain": "blocksworld",
                                              "problem_pddl": P02_PROBLEM, "plan": plan[:2]}).json()
    assert short["valid"] is False and short["failed_step"] is None
    assert set(short["unmet_goals"]) == {"(on b2 b3)", "(on b3 b1)"}
    assert short["explanation"].startswith("every step applies, but the goal is not reached")
    assert "b2 is not on top of b3" in short["explanation"]
    assert "b3 is not on top of b1" in short["explanation"]


# --- /v1/domains -----------------------------------------------------------------------------


def test_domains_list_and_detail(client: httpx.Client) -> None:
    items = client.get("/v1/domains").json()["items"]
    folder = Path(os.environ.get("DUPLEX_DOMAINS_DIR") or ROOT / "domains")  # as the server
    on_disk = sorted(p.parent.name for p in folder.glob("*/domain.yaml"))
    assert sorted(d["id"] for d in items) == on_disk
    assert all(d["builtin"] is True and d["title"] and d["planner_config"] for d in items)

    detail = client.get("/v1/domains/blocksworld")
    assert detail.status_code == 200
    body = detail.json()
    assert body["pddl"] == (folder / "blocksworld" / "domain.pddl").read_text()
    assert set(body["predicates"]) == {"on", "on-table", "clear", "holding", "arm-empty"}
    assert body["predicates"]["on"]["arg_types"] == [["object"], ["object"]]
    assert set(body["actions"]) == {"pickup", "putdown", "stack", "unstack"}
    schema = body["extraction_schema"]
    assert schema["type"] == "object"
    assert {"objects", "init", "goal"} <= set(schema["properties"])
    assert set(json.dumps(schema).split('"')) >= set(body["predicates"])
    assert body["example"]["task"] and body["example"]["extraction"]["goal"]
    by_alias = client.get("/v1/domains/blocksworld-4ops")
    assert by_alias.status_code == 200 and by_alias.json()["id"] == "blocksworld"


# --- the slow system (scripted slow model) ---------------------------------------------------


def test_slow_system_repairs_the_job_and_streams_it(servers: Servers, fake: FakeLLM) -> None:
    with servers.client("slow") as client:
        response = _plan(client, _tagged(UNREAD_GOAL_TASK) + " " + PAUSE)
        assert response.status_code == 202, response.text
        job_id = response.json()["id"]
        events = list(sse_events(client, f"/v1/jobs/{job_id}/events"))
        _check_stream(events, job_id)
        statuses = [e.data["status"] for e in events if e.event == "status"]
        assert statuses[-1] == "succeeded"
        assert {"queued", "running"} & set(statuses[:-1]), statuses  # seen while it ran
        final = client.get(f"/v1/jobs/{job_id}").json()
        assert final["system"] == "slow" and final["plan"] and final["rounds_used"] >= 1
        attempts = client.get(f"/v1/jobs/{job_id}/attempts").json()["items"]
        assert attempts[0]["kind"] == "fast" and attempts[-1]["kind"] == "llm_repair"
        assert attempts[-1]["outcome"] == "succeeded" and attempts[-1]["plan"] == final["plan"]
        (call,) = attempts[-1]["llm_calls"]
        assert call["purpose"] == "repair" and call["parsed"]["extraction"]["goal"]
        assert any("Task:" in m["content"] for m in call["messages"])
        prompts = [r.last_user_message for r in fake.completion_requests]
        assert any(final["task"].strip() in p for p in prompts)


def test_cancel_running_and_queued_jobs(servers: Servers) -> None:
    with servers.client("slow") as client:
        running = _plan(client, _tagged(UNREAD_GOAL_TASK) + " " + HOLD).json()["id"]
        wait_status(client, running, "running")
        # One worker slot, busy with the first job: the second waits in the queue.
        queued = _plan(client, _tagged(UNREAD_GOAL_TASK) + " " + HOLD).json()["id"]
        wait_status(client, queued, "queued")

        response = client.delete(f"/v1/jobs/{queued}")
        assert response.status_code == 200, response.text
        assert response.json()["status"] == "cancelled"
        assert response.json()["failure_reason"] == "cancelled"

        response = client.delete(f"/v1/jobs/{running}")
        assert response.status_code == 202, response.text
        assert response.json()["cancel_requested"] is True
        assert response.json()["status"] == "running"
        final = wait_final(client, running, timeout_s=HOLD_S + 10)
        assert final["status"] == "cancelled" and final["plan"] is None

        again = client.delete(f"/v1/jobs/{running}")
        assert again.status_code == 200 and again.json()["version"] == final["version"]
        assert client.get(f"/v1/jobs/{queued}").json()["status"] == "cancelled"
        assert client.get(f"/v1/jobs/{queued}").json()["attempts"] == 1  # only the fast one


def test_history_survives_a_restart(servers: Servers) -> None:
    with servers.client("slow") as client:
        job_id = _plan(client, _tagged(UNREAD_GOAL_TASK)).json()["id"]
        final = wait_final(client, job_id)
        assert final["status"] == "succeeded"
        attempts = client.get(f"/v1/jobs/{job_id}/attempts").json()
    assert any(a["revision"] for a in attempts["items"])
    assert any(a["diagnostics"] for a in attempts["items"])
    assert any(a["llm_calls"] for a in attempts["items"])

    servers.slow = restart(servers.slow, servers.slow_dir)
    with servers.client("slow") as client:
        assert client.get(f"/v1/jobs/{job_id}/attempts").json() == attempts
        again = client.get(f"/v1/jobs/{job_id}").json()
        assert {k: again[k] for k in ("status", "plan", "plan_words", "version")} == {
            k: final[k] for k in ("status", "plan", "plan_words", "version")}


def test_one_json_access_line_per_request(client: httpx.Client, servers: Servers) -> None:
    trace = "trace-" + uuid.uuid4().hex
    response = client.get("/healthz", headers={"X-Request-ID": trace})
    assert response.status_code == 200 and response.headers["x-request-id"] == trace
    deadline = time.monotonic() + 5
    while True:
        lines = [json.loads(line) for line in servers.plain.log.read_text().splitlines()
                 if trace in line]
        if lines or time.monotonic() > deadline:
            break
        time.sleep(0.05)
    # Ours, with the request id and the client; uvicorn's own access line is off.
    assert len(lines) == 1, lines
    (line,) = lines
    assert (line["logger"], line["path"], line["status"]) == ("duplex.api", "/healthz", 200)
    assert line["client"].startswith("127.0.0.1:") and line["duration_ms"] >= 0
