"""The arq workers under faults: a worker SIGKILLed mid-round, and Redis going away and coming
back. Real redis-server, real `duplex worker` and `duplex serve` processes, Fast Downward; the
LLMs are scripted fakes over HTTP."""

from __future__ import annotations

import signal
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
from fakes.fake_llm import FakeLLM, Reply
from support.slow import (
    GOOD_EXTRACTION,
    MISSING_ARM_EMPTY,
    attempts,
    blocksworld_only,
    db_rows,
    marked_processes,
    post_plan,
    private_redis,
    redis_url_for_tests,
    repair_answer,
    running_service,
    wait_final,
    wait_for,
)


@pytest.fixture
def mark() -> Iterator[str]:
    value = f"worker-{uuid.uuid4().hex[:8]}"
    yield value
    # No planner that this test's processes started outlives them.
    wait_for(lambda: not marked_processes(value), 10, "planner processes remain")


@pytest.fixture
def fast() -> Iterator[FakeLLM]:
    with FakeLLM() as fake:
        fake.set_default(Reply.json(MISSING_ARM_EMPTY))
        yield fake


@pytest.fixture
def slow() -> Iterator[FakeLLM]:
    with FakeLLM() as fake:
        yield fake


def test_worker_killed_mid_round_the_job_completes_once(
    tmp_path: Path, mark: str, fast: FakeLLM, slow: FakeLLM,
) -> None:
    marker = f"K{uuid.uuid4().hex[:8]}"
    # Slow enough that the kill lands while the round waits for the model.
    slow.when(marker, Reply.json(repair_answer(GOOD_EXTRACTION), delay_s=2.5))
    for redis_url in redis_url_for_tests(tmp_path / "redis"):
        with (
            running_service(tmp_path, database="k.db", mark=mark, redis_url=redis_url,
                            slow_url=slow.url, fast_url=fast.url, DUPLEX_JOB_LEASE_S="3",
                            DUPLEX_LLM_TIMEOUT_S="20") as service,
            service.client() as client,
        ):
            response = post_plan(client, marker)
            assert response.status_code == 202, response.text
            job_id = response.json()["id"]
            wait_for(lambda: any(marker in r.last_user_message for r in slow.requests), 20,
                     "the worker never asked the slow model")
            service.workers[0].kill()
            mid = client.get(f"/v1/jobs/{job_id}").json()
            assert mid["status"] == "running" and mid["attempts"] == 1, mid

            service.add_worker()  # takes over once the dead worker's lease runs out
            job = wait_final(client, job_id)
            history = attempts(client, job_id)

    assert job["status"] == "succeeded" and job["system"] == "slow", job
    assert len([r for r in slow.requests if marker in r.last_user_message]) == 2
    # The killed round left nothing behind; the redone round is stored exactly once, whole.
    assert [(a["system"], a["round"], a["kind"]) for a in history] == [
        ("fast", 0, "fast"), ("slow", 1, "llm_repair")]
    per_seq = db_rows(service.database_path,
                      "SELECT seq, COUNT(*) FROM attempts WHERE job_id = ? GROUP BY seq", job_id)
    assert per_seq == [(1, 1), (2, 1)]
    per_round = db_rows(service.database_path,
                        "SELECT system, round, COUNT(*) FROM attempts WHERE job_id = ? "
                        "GROUP BY system, round ORDER BY system, round", job_id)
    assert per_round == [("fast", 0, 1), ("slow", 1, 1)]
    calls = db_rows(service.database_path,
                    "SELECT a.seq, COUNT(c.id) FROM attempts a LEFT JOIN llm_calls c "
                    "ON c.attempt_id = a.id WHERE a.job_id = ? GROUP BY a.seq", job_id)
    assert calls == [(1, 1), (2, 1)]
    assert history[1]["revision"]["parent_id"] == history[0]["revision"]["id"]
    assert db_rows(service.database_path,
                   "SELECT COUNT(*) FROM problem_revisions WHERE job_id = ?", job_id) == [(2,)]


def test_redis_down_fast_path_still_answers_and_queued_jobs_complete_later(
    tmp_path: Path, mark: str, fast: FakeLLM, slow: FakeLLM,
) -> None:
    good, bad = f"G{uuid.uuid4().hex[:8]}", f"B{uuid.uuid4().hex[:8]}"
    fast.when(good, Reply.json(GOOD_EXTRACTION))
    slow.set_default(Reply.json(repair_answer(GOOD_EXTRACTION)))
    # Always a Redis of our own: this test stops it.
    for redis in private_redis(tmp_path / "redis"):
        with (
            running_service(tmp_path, database="r.db", mark=mark, redis_url=redis.url,
                            slow_url=slow.url, fast_url=fast.url) as service,
            service.client() as client,
        ):
            redis.stop()
            ok = post_plan(client, good)
            assert ok.status_code == 200, ok.text
            assert ok.json()["status"] == "succeeded" and ok.json()["system"] == "fast"
            queued_ids = []
            for n in range(2):
                response = post_plan(client, f"{bad}-{n}")
                assert response.status_code == 202, response.text
                queued_ids.append(response.json()["id"])
            for job_id in queued_ids:
                assert client.get(f"/v1/jobs/{job_id}").json()["status"] == "queued"
            assert not any(bad in r.last_user_message for r in slow.requests)
            time.sleep(1.5)  # several of the worker's queue polls fail meanwhile
            assert service.workers[0].process.poll() is None, service.workers[0].output()

            redis.start()  # the same port: the sweeper finds the queued jobs, enqueues them
            for job_id in queued_ids:
                job = wait_final(client, job_id)
                assert job["status"] == "succeeded" and job["system"] == "slow", job


def test_a_worker_stops_on_sigterm_while_redis_is_down(
    tmp_path: Path, mark: str, fast: FakeLLM, slow: FakeLLM,
) -> None:
    """arq's shutdown still talks to Redis, and the worker retries Redis without end while it
    runs: with Redis gone that shutdown waited for ever. Now it gives up after a few tries."""
    for redis in private_redis(tmp_path / "redis"):
        with running_service(tmp_path, database="stop.db", mark=mark, redis_url=redis.url,
                             slow_url=slow.url, fast_url=fast.url) as service:
            worker = service.workers[0]
            redis.stop()
            time.sleep(1.0)  # its queue polls fail and retry meanwhile
            assert worker.process.poll() is None, worker.output()
            started = time.monotonic()
            worker.process.send_signal(signal.SIGTERM)
            code = worker.process.wait(timeout=20)
            took = time.monotonic() - started
            output = worker.output()
    assert code == 0, output
    assert took < 10, f"{took:.1f} s to stop"
    assert "Redis was unreachable while the worker stopped" in output


async def test_a_worker_that_loses_its_lease_mid_round_stores_nothing(
    tmp_path: Path, mark: str, fast: FakeLLM, slow: FakeLLM,
) -> None:
    """The job function itself (as both queues run it): while worker A waits for the slow
    model, worker B takes the job over; A notices through its lease and drops its round."""
    import asyncio

    import httpx

    from app.db import repo
    from app.db.migrate import upgrade_to_head
    from app.db.session import make_engine, make_sessionmaker
    from app.llm.client import LLMClient, LLMConfig
    from app.pipeline.evaluate import PlannerBudget
    from app.pipeline.fast import FastContext, run_fast
    from app.pipeline.slow import SlowContext, run_slow_job
    from app.pipeline.store import store_attempt
    from app.planning.domains.library import load_library
    from app.planning.downward.solve import SolverLimits

    database = tmp_path / "lease.db"
    url = f"sqlite+aiosqlite:///{database}"
    await upgrade_to_head(url)
    library = await asyncio.to_thread(load_library, blocksworld_only(tmp_path))
    spec = library.get("blocksworld")
    assert spec is not None
    engine = make_engine(url)
    sessions = make_sessionmaker(engine)

    def take_over(request: dict[str, object]) -> Reply:
        # Worker B claims the job while A's call is in flight (A's lease has "expired").
        db_rows(database, "UPDATE jobs SET lease_owner = 'worker-b' WHERE id = ?", job_id)
        return Reply.json(repair_answer(GOOD_EXTRACTION), delay_s=2.0)

    slow.set_default(take_over)
    try:
        async with httpx.AsyncClient() as http:
            slots = asyncio.Semaphore(1)
            limits = SolverLimits(time_limit_s=20)
            attempt = await run_fast(
                FastContext(llm=LLMClient(LLMConfig(fast.url, "fast", max_retries=0), http),
                            planner_slots=slots),
                spec, "b1 is on b2; put b2 on b1", budget=PlannerBudget(limits=limits))
            assert attempt.failure_reason is not None
            async with sessions() as session:
                job = await repo.create_job(session, tenant="t", domain_id="blocksworld",
                                            task="b1 is on b2; put b2 on b1")
                job_id = job.id
                await store_attempt(session, job_id=job_id, attempt=attempt,
                                    parent_revision_id=None)
                await session.commit()
            ctx = SlowContext(
                sessions=sessions, library=library,
                slow_llm=LLMClient(LLMConfig(slow.url, "slow", max_retries=0), http),
                planner_slots=slots, max_rounds=2, planner_limits=limits, lease_s=3.0,
            )
            result = await run_slow_job(ctx, job_id, owner="worker-a")
    finally:
        await engine.dispose()
    assert result is None  # not A's job any more
    assert len(slow.requests) == 1
    assert db_rows(database, "SELECT system, COUNT(*) FROM attempts WHERE job_id = ? "
                             "GROUP BY system", job_id) == [("fast", 1)]
    assert db_rows(database, "SELECT status, lease_owner FROM jobs WHERE id = ?",
                   job_id) == [("running", "worker-b")]
