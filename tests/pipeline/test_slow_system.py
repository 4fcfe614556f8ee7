"""The slow system end to end: `duplex serve` with Redis, real arq workers (`duplex worker`),
real Fast Downward; the fast and the slow LLM are scripted fakes over HTTP.

One service (API + worker) serves the module; each test posts its own jobs, told apart by a
marker in the task text that the fakes match on.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import threading
import time
import uuid
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest
from fakes.fake_llm import FakeLLM, Reply
from support.slow import (
    GOOD_EXTRACTION,
    MISSING_ARM_EMPTY,
    STILL_BROKEN,
    Service,
    attempts,
    db_rows,
    marked_processes,
    post_plan,
    redis_url_for_tests,
    repair_answer,
    running_service,
    wait_final,
    wait_for,
)

from app.client import verify_webhook

WEBHOOK_SECRET = "s3cret-for-tests"
MAX_ROUNDS = 2


@pytest.fixture(scope="module")
def fakes() -> Iterator[tuple[FakeLLM, FakeLLM]]:
    with FakeLLM() as fast, FakeLLM() as slow:
        # Unless a test says otherwise, the fast model misses (arm-empty).
        fast.set_default(Reply.json(MISSING_ARM_EMPTY))
        yield fast, slow


@pytest.fixture(scope="module")
def mark() -> str:
    return f"slow-{uuid.uuid4().hex[:8]}"


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory, fakes: tuple[FakeLLM, FakeLLM],
            mark: str) -> Iterator[Service]:
    tmp = tmp_path_factory.mktemp("slow")
    fast, slow = fakes
    for redis_url in redis_url_for_tests(tmp / "redis"):
        with running_service(
            tmp, database="duplex.db", mark=mark, redis_url=redis_url, slow_url=slow.url,
            fast_url=fast.url, DUPLEX_MAX_REPAIR_ROUNDS=str(MAX_ROUNDS),
            DUPLEX_LLM_TIMEOUT_S="1", DUPLEX_WEBHOOK_SECRET=WEBHOOK_SECRET,
            # The webhook receiver listens on loopback, which webhooks reach only when allowed.
            DUPLEX_WEBHOOK_ALLOW="127.0.0.1",
        ) as svc:
            yield svc
        # Every planner the service started has ended with it.
        wait_for(lambda: not marked_processes(mark), 10, "planner processes remain")


def _marker() -> str:
    return f"T{uuid.uuid4().hex[:10]}"


def test_slow_system_repairs_a_missing_fact(service: Service,
                                            fakes: tuple[FakeLLM, FakeLLM]) -> None:
    _, slow = fakes
    marker = _marker()
    slow.when(marker, Reply.json(repair_answer(GOOD_EXTRACTION)))
    with service.client() as client:
        response = post_plan(client, marker)
        assert response.status_code == 202, response.text
        body = response.json()
        assert body["status"] in ("queued", "running")
        assert body["fast"]["failure_reason"] == "unsolvable"
        assert response.headers["Location"] == f"/v1/jobs/{body['id']}"
        job = wait_final(client, body["id"])
        history = attempts(client, body["id"])
        first, last = history[0], history[-1]
        # The plan holds on the repaired problem, checked by the service's own validator.
        verdict = client.post("/v1/validate", json={
            "domain": "blocksworld", "problem_pddl": last["revision"]["pddl"],
            "plan": job["plan"]}).json()

    assert job["status"] == "succeeded", job
    assert job["system"] == "slow"
    assert job["attempts"] >= 2 and job["rounds_used"] == 1
    assert verdict["valid"] is True, verdict
    assert job["plan"][-1] == "(stack b2 b1)" and job["plan"] == last["plan"]
    assert (first["system"], first["kind"], first["outcome"]) == ("fast", "fast", "failed")
    assert (last["system"], last["kind"], last["outcome"]) == ("slow", "llm_repair", "succeeded")
    # Two problem revisions, the repaired one a child of the fast one.
    assert first["revision"]["parent_id"] is None
    assert last["revision"]["parent_id"] == first["revision"]["id"]
    assert "(arm-empty)" in last["revision"]["pddl"]
    assert "(arm-empty)" not in first["revision"]["pddl"]
    revisions = db_rows(service.database_path,
                        "SELECT id, parent_id FROM problem_revisions WHERE job_id = ?", body["id"])
    assert len(revisions) >= 2

    # The fast attempt's Level-3 diagnostics are stored, and they are what the repair prompt got.
    codes = {d["code"] for d in first["diagnostics"]}
    assert any(d["level"] == 3 for d in first["diagnostics"]), first["diagnostics"]
    stored = db_rows(service.database_path,
                     "SELECT d.code FROM diagnostics d JOIN attempts a ON d.attempt_id = a.id "
                     "WHERE a.job_id = ? AND a.kind = 'fast'", body["id"])
    assert {code for (code,) in stored} == codes
    repair_prompt = last["llm_calls"][0]["messages"][-1]["content"]
    assert any(f"[{code}]" in repair_prompt for code in codes)
    assert "arm-empty" in repair_prompt
    received = [r for r in slow.requests if marker in r.last_user_message]
    assert len(received) == 1
    # Both model calls are stored with the attempt that made them.
    assert first["llm_calls"][0]["purpose"] == "extract"
    assert last["llm_calls"][0]["purpose"] == "repair"
    assert json.loads(last["llm_calls"][0]["raw_response"])["extraction"] == GOOD_EXTRACTION


@pytest.mark.parametrize("case", ["junk", "same_revision_twice", "timeout"])
def test_bad_slow_model_ends_the_job_with_a_typed_reason(
    service: Service, fakes: tuple[FakeLLM, FakeLLM], case: str,
) -> None:
    _, slow = fakes
    marker = _marker()
    answer = {
        "junk": Reply.text("Sorry, I would rather write a poem about blocks."),
        "same_revision_twice": Reply.json(repair_answer(STILL_BROKEN)),
        "timeout": Reply.json(repair_answer(GOOD_EXTRACTION), delay_s=4.0),  # timeout is 1 s
    }[case]
    slow.when(marker, answer)
    with service.client() as client:
        response = post_plan(client, marker)
        assert response.status_code == 202, response.text
        job = wait_final(client, response.json()["id"])
        history = attempts(client, job["id"])
    expected = {"junk": "slow_llm_error", "same_revision_twice": "no_progress",
                "timeout": "llm_timeout"}[case]
    assert job["status"] == "failed" and job["failure_reason"] == expected, job
    slow_attempts = [a for a in history if a["system"] == "slow"]
    # Bounded: never more rounds than configured, and each one stored with its LLM call.
    assert len(slow_attempts) == MAX_ROUNDS == job["rounds_used"]
    assert [a["round"] for a in slow_attempts] == [1, 2]
    assert all(len(a["llm_calls"]) == 1 for a in slow_attempts)
    assert len([r for r in slow.requests if marker in r.last_user_message]) == MAX_ROUNDS
    if case == "junk":
        assert all(a["failure_reason"] == "slow_llm_error" for a in slow_attempts)
        assert slow_attempts[0]["llm_calls"][0]["parse_error"]
    if case == "timeout":
        assert all("timeout" in (a["llm_calls"][0]["error"] or "") for a in slow_attempts)
        assert all(a["failure_reason"] == "llm_timeout" for a in slow_attempts)
        assert "rounds 1-2 llm_timeout" in job["failure_message"], job
    if case == "same_revision_twice":
        # Round 1 made a new (still unsolvable) revision; round 2 repeated it.
        assert slow_attempts[0]["failure_reason"] == "unsolvable"
        assert slow_attempts[0]["revision"]["id"] == slow_attempts[1]["revision"]["id"]


class _Receiver:
    """A tiny webhook receiver: answers the scripted statuses in order, then 200."""

    def __init__(self, statuses: list[int]) -> None:
        self.statuses = statuses
        self.received: list[tuple[dict[str, str], bytes]] = []
        receiver = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:
                body = self.rfile.read(int(self.headers.get("Content-Length") or 0))
                receiver.received.append(({k.lower(): v for k, v in self.headers.items()}, body))
                status = receiver.statuses.pop(0) if receiver.statuses else 200
                self.send_response(status)
                self.send_header("Content-Length", "0")
                self.end_headers()

            def log_message(self, format: str, *args: Any) -> None:
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server.server_address[1]}/hook"

    def __enter__(self) -> _Receiver:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.server.shutdown()
        self.server.server_close()


def test_webhook_is_signed_retried_and_recorded(service: Service,
                                                fakes: tuple[FakeLLM, FakeLLM]) -> None:
    _, slow = fakes
    marker = _marker()
    slow.when(marker, Reply.json(repair_answer(GOOD_EXTRACTION)))
    with _Receiver([503, 500]) as receiver, service.client() as client:
        response = post_plan(client, marker, webhook_url=receiver.url)
        assert response.status_code == 202, response.text
        job_id = response.json()["id"]
        job = wait_final(client, job_id)
        assert job["status"] == "succeeded"
        wait_for(lambda: len(receiver.received) >= 3, 15, "the webhook was not retried")
        deliveries = wait_for(lambda: len(db_rows(
            service.database_path, "SELECT attempt_no FROM webhook_deliveries WHERE job_id = ?",
            job_id)) == 3 and db_rows(
            service.database_path,
            "SELECT attempt_no, status_code, url, payload_sha256 FROM webhook_deliveries "
            "WHERE job_id = ? ORDER BY attempt_no", job_id), 10, "deliveries not recorded")
    assert [(no, status) for no, status, _, _ in deliveries] == [(1, 503), (2, 500), (3, 200)]
    assert {url for _, _, url, _ in deliveries} == {receiver.url}
    for headers, body in receiver.received:
        expected = "sha256=" + hmac.new(WEBHOOK_SECRET.encode(), body, hashlib.sha256).hexdigest()
        assert hmac.compare_digest(headers["x-duplex-signature"], expected)
        assert headers["x-duplex-job"] == job_id
        assert hashlib.sha256(body).hexdigest() == deliveries[0][3]
        # Each try is signed at its own time, so a receiver can refuse replays.
        assert verify_webhook(WEBHOOK_SECRET, body, headers)
        sent_at = int(headers["x-duplex-timestamp"])
        assert abs(time.time() - sent_at) < 120
        assert not verify_webhook(WEBHOOK_SECRET, body, headers, now=sent_at + 3600)
    payload = json.loads(receiver.received[-1][1])
    assert payload["job_id"] == job_id and payload["status"] == "succeeded"
    assert payload["plan"] == job["plan"]
    # A wrong secret does not verify: the signature really depends on the key.
    forged = "sha256=" + hmac.new(b"other", receiver.received[0][1], hashlib.sha256).hexdigest()
    assert forged != receiver.received[0][0]["x-duplex-signature"]


# --- embedded mode (no REDIS_URL) ----------------------------------------------------------------


def _shape(history: list[dict[str, Any]]) -> list[tuple[Any, ...]]:
    return [(a["system"], a["round"], a["kind"], a["extractor"], a["outcome"],
             a["failure_reason"], a["revision"]["source"], a["revision"]["sha256"],
             a["revision"]["parent_id"] is not None, len(a["llm_calls"]),
             sorted(d["code"] for d in a["diagnostics"]), a["plan"])
            for a in history]


def test_in_process_mode_runs_the_same_job_with_the_same_records(
    tmp_path: Path, service: Service, fakes: tuple[FakeLLM, FakeLLM], mark: str,
) -> None:
    fast, slow = fakes
    marker = _marker()
    slow.when(marker, Reply.json(repair_answer(GOOD_EXTRACTION)))
    with (
        running_service(tmp_path, database="embedded.db", mark=mark, redis_url=None,
                        slow_url=slow.url, fast_url=fast.url,
                        DUPLEX_MAX_REPAIR_ROUNDS=str(MAX_ROUNDS)) as embedded,
        embedded.client() as client,
    ):
        response = post_plan(client, marker)
        assert response.status_code == 202
        job = wait_final(client, response.json()["id"])
        in_process = attempts(client, job["id"])
    with service.client() as client:
        response = post_plan(client, marker)
        assert response.status_code == 202
        reference = wait_final(client, response.json()["id"])
        via_redis = attempts(client, reference["id"])
    assert job["status"] == reference["status"] == "succeeded"
    assert (job["system"], job["rounds_used"], job["plan"]) == (
        reference["system"], reference["rounds_used"], reference["plan"])
    assert _shape(in_process) == _shape(via_redis)


def test_without_a_slow_model_the_job_fails_at_once_with_the_real_reason(
    tmp_path: Path, fakes: tuple[FakeLLM, FakeLLM], mark: str,
) -> None:
    fast, _ = fakes
    with running_service(tmp_path, database="noslow.db", mark=mark, redis_url=None,
                         slow_url=None, fast_url=fast.url) as embedded, embedded.client() as client:
        response = post_plan(client, _marker())
        # The fast model's extraction is unsolvable and nothing can repair it here: final at once.
        assert response.status_code == 200, response.text
        job = response.json()
        history = attempts(client, job["id"])
    assert job["status"] == "failed" and job["failure_reason"] == "unsolvable", job
    assert job["failure_message"] == history[0]["failure_message"]
    assert "DUPLEX_SLOW_LLM_BASE_URL" in job["repair_skipped"]
    assert (job["system"], job["rounds_used"]) == ("fast", 0)
    assert [a["system"] for a in history] == ["fast"]


def test_in_process_the_fast_path_and_the_worker_hold_leases_under_their_own_names(
    tmp_path: Path, fakes: tuple[FakeLLM, FakeLLM], mark: str,
) -> None:
    """One process, two lease holders: its in-process worker and its fast path. Under one name,
    a fast request that outlived its lease could finish a job the worker had taken over."""
    fast, slow = fakes
    to_worker, in_fast = _marker(), _marker()
    slow.when(to_worker, Reply.json(repair_answer(GOOD_EXTRACTION), delay_s=3.0))
    fast.when(in_fast, Reply.json(GOOD_EXTRACTION, delay_s=3.0))
    with (
        running_service(tmp_path, database="owners.db", mark=mark, redis_url=None,
                        slow_url=slow.url, fast_url=fast.url) as embedded,
        embedded.client() as client,
    ):
        def running_owner(task_marker: str) -> str | None:
            rows = db_rows(embedded.database_path, "SELECT lease_owner FROM jobs WHERE "
                           "status = 'running' AND task LIKE ?", f"%{task_marker}%")
            return str(rows[0][0]) if rows and rows[0][0] else None

        queued = post_plan(client, to_worker)  # the fast model misses: on to the worker
        assert queued.status_code == 202
        worker = wait_for(lambda: running_owner(to_worker), 10, "the worker took no lease")
        answered: dict[str, Any] = {}

        def plan_fast() -> None:
            with embedded.client() as own:
                answered["response"] = post_plan(own, in_fast)

        posting = threading.Thread(target=plan_fast)
        posting.start()
        try:
            fast_owner = wait_for(lambda: running_owner(in_fast), 10, "no fast-path lease")
        finally:
            posting.join(30)
        assert answered["response"].status_code == 200, answered["response"].text
        assert wait_final(client, queued.json()["id"])["status"] == "succeeded"
    assert fast_owner != worker
    assert fast_owner.startswith("api-") and worker.startswith("api-")
