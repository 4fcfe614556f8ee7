"""An arq worker improves the plan of a job it solved (issue 29): real redis-server, `duplex
worker` and `duplex serve` processes, Fast Downward; the LLMs are scripted fakes over HTTP. With
Redis the API runs no slow job, so the improvement attempts of a job the slow system solved are
the worker's."""

from __future__ import annotations

import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from fakes.fake_llm import FakeLLM, Reply
from support.slow import (
    GOOD_EXTRACTION,
    MISSING_ARM_EMPTY,
    attempts,
    marked_processes,
    post_plan,
    redis_url_for_tests,
    repair_answer,
    running_service,
    wait_final,
    wait_for,
)


@pytest.fixture
def mark() -> Iterator[str]:
    value = f"improve-{uuid.uuid4().hex[:8]}"
    yield value
    wait_for(lambda: not marked_processes(value), 10, "planner processes remain")


def _improved(client: httpx.Client, job_id: str, timeout_s: float = 60) -> dict[str, Any]:
    deadline = time.monotonic() + timeout_s
    while True:
        job: dict[str, Any] = client.get(f"/v1/jobs/{job_id}").json()
        if job["improvement"] is not None and job["improvement"]["state"] != "running":
            return job
        assert time.monotonic() < deadline, job
        time.sleep(0.2)


def test_a_worker_improves_the_plan_of_a_job_it_solved(tmp_path: Path, mark: str) -> None:
    marker = f"W{uuid.uuid4().hex[:8]}"
    with FakeLLM() as fast, FakeLLM() as slow:
        fast.set_default(Reply.json(MISSING_ARM_EMPTY))
        slow.when(marker, Reply.json(repair_answer(GOOD_EXTRACTION)))
        for redis_url in redis_url_for_tests(tmp_path / "redis"):
            with (
                running_service(tmp_path, database="w.db", mark=mark, redis_url=redis_url,
                                slow_url=slow.url, fast_url=fast.url) as service,
                service.client() as client,
            ):
                response = post_plan(client, marker, quality="optimal", quality_budget_s=30)
                assert response.status_code == 202, response.text
                job_id = response.json()["id"]
                solved = wait_final(client, job_id)
                assert solved["status"] == "succeeded" and solved["system"] == "slow", solved
                job = _improved(client, job_id)
                history = attempts(client, job_id)
    kinds = [a["kind"] for a in history]
    assert kinds[:2] == ["fast", "llm_repair"] and set(kinds[2:]) == {"plan_improvement"}, kinds
    # Two blocks: the repaired plan is already optimal, which the optimal search proves.
    assert job["improvement"]["state"] == "optimal", job["improvement"]
    assert job["optimal"] is True and job["lower_bound"] == job["cost"] == solved["cost"]
    assert job["plan"] == solved["plan"] and job["plan_revision"] == 1
    proof = [a for a in history[2:] if a["planner_output"]["config"] == "astar-lmcut"]
    assert proof and any(d["code"] == "plan_proven_optimal" for d in proof[-1]["diagnostics"])
