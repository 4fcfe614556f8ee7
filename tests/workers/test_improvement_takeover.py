"""A plan improvement outlives the process searching it (issue 29): real ``duplex serve`` and
``duplex worker`` processes, real Fast Downward, SQLite, the rules extractor. A search holds a
lease on its job; when its process is killed (SIGKILL) or stopped (SIGTERM), the embedded
service's next start, or an arq worker's sweeper once the lease ran out, searches on with the
budget left, and the job ends its improvement with ``resumes: 1`` and no lease held.

The task is the 14-block tower of tests/support/blocks.py: no proof of optimality in seconds,
so its improvement runs its whole budget."""

from __future__ import annotations

import json
import signal
import time
import uuid
from collections.abc import Iterator
from datetime import datetime
from pathlib import Path
from typing import Any

import httpx
import pytest
from support.api import launch, wait_up
from support.blocks import LARGE_TASK
from support.slow import (
    db_rows,
    marked_processes,
    redis_url_for_tests,
    service_env,
    start_service,
    wait_for,
)

BUDGET_S = 10.0
LEASE = {"DUPLEX_IMPROVEMENT_LEASE_S": "3", "DUPLEX_SWEEP_INTERVAL_S": "1"}
"""A lease renewed every second: the budget left is known to a second."""


@pytest.fixture
def mark() -> Iterator[str]:
    value = f"takeover-{uuid.uuid4().hex[:8]}"
    yield value
    wait_for(lambda: not marked_processes(value), 15, "planner processes remain")


def _post(client: httpx.Client) -> dict[str, Any]:
    answer = client.post("/v1/plans", json={
        "domain": "blocksworld", "task": LARGE_TASK,
        "options": {"quality": "improve", "quality_budget_s": BUDGET_S}})
    job: dict[str, Any] = answer.raise_for_status().json()
    assert job["status"] == "succeeded" and job["improvement"]["state"] == "running", job
    return job


def _stored(database: Path, job_id: str) -> tuple[dict[str, Any], str | None]:
    [(improvement, owner)] = db_rows(
        database, "SELECT improvement, lease_owner FROM jobs WHERE id = ?", job_id)
    return json.loads(improvement), owner


def _search_a_while(database: Path, job_id: str) -> None:
    """Let the first process search (and renew its lease) for about half the budget."""
    time.sleep(BUDGET_S / 2)
    state, owner = _stored(database, job_id)
    assert state["state"] == "running" and owner is not None, (state, owner)


def _ended(database: Path, job_id: str, timeout_s: float) -> dict[str, Any]:
    def ended() -> dict[str, Any] | None:
        state, owner = _stored(database, job_id)
        return None if state["state"] == "running" or owner is not None else state

    found: dict[str, Any] = wait_for(ended, timeout_s, "the improvement did not end",
                                     poll_s=0.2)
    return found


def _assert_taken_over(state: dict[str, Any]) -> None:
    assert state["state"] == "finished", state
    assert state["resumes"] == 1, state
    # The second process had only what the first left: about half the budget.
    searched = (datetime.fromisoformat(state["finished_at"])
                - datetime.fromisoformat(state["resumed_at"])).total_seconds()
    assert searched < BUDGET_S - 1.5, state


@pytest.mark.parametrize("stop", [signal.SIGKILL, signal.SIGTERM], ids=["killed", "stopped"])
def test_the_embedded_service_searches_on_at_its_next_start(tmp_path: Path, mark: str,
                                                             stop: signal.Signals) -> None:
    database = tmp_path / "takeover.db"
    env = {**LEASE, "DUPLEX_TEST_MARK": mark, "DUPLEX_PLANNER_CONCURRENCY": "2"}
    server = wait_up(launch(tmp_path, f"sqlite+aiosqlite:///{database}", env))
    try:
        with server.client() as client:
            job = _post(client)
        _search_a_while(database, job["id"])
        server.process.send_signal(stop)
        server.process.wait(timeout=30)
        if stop is signal.SIGTERM:  # a clean stop says so, and leaves the lease to take over
            state, owner = _stored(database, job["id"])
            assert state["state"] == "interrupted" and owner is not None, (state, owner)
        server = wait_up(launch(tmp_path, server.env["DATABASE_URL"], server.env))
        state = _ended(database, job["id"], timeout_s=BUDGET_S + 30)
        _assert_taken_over(state)
        with server.client() as client:
            shown = client.get(f"/v1/jobs/{job['id']}").raise_for_status().json()
        assert shown["improvement"]["resumes"] == 1, shown
        # The plans it held before the takeover are still listed, the first one first.
        assert shown["improvement"]["plans"][0]["revision"] == 1, shown
        assert shown["cost"] <= job["cost"], shown
    finally:
        server.stop()


def test_a_worker_takes_over_the_search_of_an_api_that_died(tmp_path: Path, mark: str) -> None:
    for redis_url in redis_url_for_tests(tmp_path / "redis"):
        env = service_env(mark=mark, database_url=f"sqlite+aiosqlite:///{tmp_path / 'w.db'}",
                          redis_url=redis_url, slow_url=None, fast_url=None, **LEASE)
        service = start_service(tmp_path, env)
        try:
            with service.client() as client:
                job = _post(client)  # the fast path: the API searches
            _search_a_while(service.database_path, job["id"])
            service.server.process.kill()
            service.server.process.wait(timeout=30)
            state = _ended(service.database_path, job["id"], timeout_s=BUDGET_S + 30)
            _assert_taken_over(state)
            assert "plan improvement taken over" in service.workers[0].output()
        finally:
            service.stop()
