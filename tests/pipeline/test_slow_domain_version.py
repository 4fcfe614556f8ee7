"""A slow round of a job runs on the domain version the job was planned with, not on a newer one
(issue 26, item 2). The job is queued while no worker runs, the domain gets a new version, and
only then does a real arq worker (``duplex worker``) take the job; the slow model is a scripted
fake over HTTP, the planner the real Fast Downward."""

from __future__ import annotations

import uuid
from pathlib import Path

import pytest
from fakes.fake_llm import FakeLLM, Reply
from support.slow import redis_url_for_tests, service_env, start_service, wait_final
from support.tasks import LAMPS_DOMAIN

pytestmark = pytest.mark.timeout(300)

FLIP_PDDL = LAMPS_DOMAIN.replace("switch-on", "flip-on")
# The rules reader reads the lamp and its state, not this goal: the fast path ends with an
# empty goal, and the job goes to the slow system.
TASK = "You have 1 lamp. l1 is dark. Your goal is to have l1 glowing."
READ = {"objects": [{"name": "l1", "type": "lamp"}],
        "init": [{"predicate": "dark", "args": ["l1"]}],
        "goal": [{"predicate": "lit", "args": ["l1"]}]}


def test_a_slow_round_runs_on_the_jobs_own_domain_version(tmp_path: Path) -> None:
    with FakeLLM() as slow:
        slow.set_default(Reply.json({"analysis": "the goal is l1 lit", "extraction": READ}))
        for redis_url in redis_url_for_tests(tmp_path / "redis"):
            env = service_env(mark=f"ver-{uuid.uuid4().hex[:8]}",
                              database_url=f"sqlite+aiosqlite:///{tmp_path / 'duplex.db'}",
                              redis_url=redis_url, slow_url=slow.url, fast_url=None)
            service = start_service(tmp_path, env, workers=0)  # the job waits in the queue
            try:
                with service.client() as client:
                    created = client.post("/v1/domains", json={"pddl": LAMPS_DOMAIN})
                    assert created.status_code == 201, created.text
                    queued = client.post("/v1/plans", json={"domain": "lamps", "task": TASK})
                    assert queued.status_code == 202, queued.text
                    assert queued.json()["domain_version"] == 1
                    updated = client.put("/v1/domains/lamps", json={
                        "pddl": FLIP_PDDL,
                        "yaml": created.json()["yaml"].replace("switch-on", "flip-on")})
                    assert updated.status_code == 200 and updated.json()["version"] == 2
                    service.add_worker()
                    job = wait_final(client, queued.json()["id"])
                # Before: the round planned on version 2, whose action is flip-on.
                assert job["status"] == "succeeded" and job["system"] == "slow", job
                assert job["plan"] == ["(switch-on l1)"] and job["domain_version"] == 1
                assert slow.completion_requests, "the slow model was never asked"
            finally:
                service.stop()
