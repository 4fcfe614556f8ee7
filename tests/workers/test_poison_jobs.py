"""A job whose handling crashes every time ends ``failed`` with ``internal_error`` after
``DUPLEX_MAX_JOB_CRASHES`` tries and is never dispatched again.

The poison is the one the hostile test found: an observation holding a lone UTF-16 surrogate,
stored (as a JSON escape, which both backends' JSON columns take) before the API checked
text. Every round then asks the slow model and fails its history INSERT: without a crash count
the job stayed ``running`` and was re-dispatched at every sweep, the slow model asked each
time. Real arq workers (`duplex worker`) on a real Redis, `duplex serve`, SQLite and
PostgreSQL; only the slow model is the scripted fake. The crash count itself is also checked
statement by statement on both backends.
"""

from __future__ import annotations

import asyncio
import time
import uuid
from collections.abc import AsyncIterator, Callable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import pytest
from conftest import emptied_engine
from fakes.fake_llm import FakeLLM, Reply
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker
from support.api import backend_params, new_database
from support.slow import (
    GOOD_EXTRACTION,
    Service,
    marked_processes,
    redis_url_for_tests,
    repair_answer,
    service_env,
    start_service,
    task_text,
    wait_for,
)

from app.config import Settings
from app.db import repo
from app.db.enums import FailureReason, JobStatus
from app.db.models import Job
from app.db.repo.jobs import end_crashed_claim, fail_crashed_job
from app.db.session import make_engine, make_sessionmaker

POISON = {"objects": [{"name": "\ud800"}]}
"""A structured observation whose object no history INSERT can write (see the docstring)."""

QUEUED_GRACE_S = 5.0
"""How long the sweeper leaves a queued job alone (``sweep``'s default): a re-dispatch takes
about this plus a sweep interval."""

T0 = datetime(2026, 1, 2, 3, 4, 5, tzinfo=UTC)

SERVICE_TIMEOUT_S = 240
"""A service test starts an API and workers and waits out several re-dispatches: on a busy
machine that is more than the suite's default per-test timeout."""

Factory = async_sessionmaker[AsyncSession]


# --- helpers ------------------------------------------------------------------------------------


def _run(coro: Any) -> Any:
    return asyncio.run(coro)


async def _insert_job(database_url: str, task: str, observation: Any) -> str:
    """A queued job, as the API stored one (the sweeper dispatches it, as it would one whose
    enqueue was lost)."""
    engine = make_engine(database_url)
    try:
        async with make_sessionmaker(engine)() as session:
            job = await repo.create_job(session, tenant="t", domain_id="blocksworld", task=task,
                                        observation=observation, status=JobStatus.QUEUED)
            await session.commit()
            return job.id
    finally:
        await engine.dispose()


async def _load(database_url: str, job_id: str) -> Job:
    engine = make_engine(database_url)
    try:
        async with make_sessionmaker(engine)() as session:
            job = await repo.load_job(session, job_id=job_id)
            assert job is not None
            return job
    finally:
        await engine.dispose()


def _wait_final(database_url: str, job_id: str, seconds: float) -> Job:
    def final() -> Job | None:
        job: Job = _run(_load(database_url, job_id))
        return job if JobStatus(job.status).is_final else None

    result: Job = wait_for(final, seconds, f"job {job_id} did not end", poll_s=0.5)
    return result


def _asked(slow: FakeLLM, marker: str) -> int:
    return sum(1 for r in slow.requests if marker in r.last_user_message)


def _asked_times(slow: FakeLLM, marker: str, count: int) -> Callable[[], bool]:
    return lambda: _asked(slow, marker) == count


@contextmanager
def _service(tmp: Path, backend: str, *, mark: str, redis_url: str | None, slow_url: str,
             **extra: str) -> Iterator[Service]:
    """`duplex serve` (and, with ``redis_url``, one `duplex worker`) on a fresh database of
    ``backend``; the slow model is ``slow_url``, the fast path the offline rules."""
    database_url = new_database(backend, tmp / "db", migrate=backend == "postgres")
    env = service_env(mark=mark, database_url=f"sqlite+aiosqlite:///{tmp / 'db' / 'duplex.db'}",
                      redis_url=redis_url, slow_url=slow_url, fast_url=None, **extra)
    env["DATABASE_URL"] = database_url
    service = start_service(tmp, env)
    try:
        yield service
    finally:
        service.stop()


@pytest.fixture
def mark() -> Iterator[str]:
    value = f"poison-{uuid.uuid4().hex[:8]}"
    yield value
    wait_for(lambda: not marked_processes(value), 10, "planner processes remain")


@pytest.fixture
def slow() -> Iterator[FakeLLM]:
    with FakeLLM() as fake:
        yield fake


def _worker_logs(service: Service) -> str:
    return "".join(w.log.read_text(errors="replace") for w in service.workers)


# --- with workers -------------------------------------------------------------------------------


@pytest.mark.timeout(SERVICE_TIMEOUT_S)
@pytest.mark.parametrize("backend", backend_params())
def test_a_job_that_crashes_every_time_fails_internal_error_after_n_tries(
    tmp_path: Path, backend: str, mark: str, slow: FakeLLM,
) -> None:
    marker = f"P{uuid.uuid4().hex[:8]}"
    slow.when(marker, Reply.json(repair_answer(GOOD_EXTRACTION)))
    tries = 2
    for redis_url in redis_url_for_tests(tmp_path / "redis"):
        with _service(tmp_path, backend, mark=mark, redis_url=redis_url, slow_url=slow.url,
                      DUPLEX_MAX_JOB_CRASHES=str(tries)) as service:
            url = service.env["DATABASE_URL"]
            job_id = _run(_insert_job(url, task_text(marker), POISON))
            job = _wait_final(url, job_id, tries * (QUEUED_GRACE_S + 10) + 20)
            asked = _asked(slow, marker)
            # Never dispatched again: over several sweeps past the grace, nothing happens.
            time.sleep(QUEUED_GRACE_S + 2)
            later = _run(_load(url, job_id))
            logs = _worker_logs(service)

    assert job.status == JobStatus.FAILED, (job.status, job.failure_message, logs[-3000:])
    assert job.failure_reason == FailureReason.INTERNAL_ERROR
    assert job.failure_message is not None
    assert f"crashed on this job {tries} times" in job.failure_message
    # The type of the last crash only (its text quotes SQL and data): the drivers differ.
    error = {"sqlite": "UnicodeEncodeError", "postgres": "DataError"}[backend]
    assert f"(last: {error})" in job.failure_message, job.failure_message
    assert job.crashes == tries and job.lease_owner is None and job.finished_at is not None
    # Each try asked the slow model once, and its round crashed storing what came back.
    assert asked == tries, asked
    assert _asked(slow, marker) == tries
    assert (later.version, later.status) == (job.version, job.status)
    assert logs.count('"msg": "slow job crashed"') == tries, logs[-3000:]


@pytest.mark.timeout(SERVICE_TIMEOUT_S)
def test_a_job_whose_worker_dies_every_time_fails_at_the_next_dispatch(
    tmp_path: Path, mark: str, slow: FakeLLM,
) -> None:
    """A crash that no handler sees (SIGKILL, the OOM killer) counts too: each claim counts
    until it ends in order, so the dispatch after the last allowed death fails the job before
    any work, without asking the slow model again."""
    marker = f"D{uuid.uuid4().hex[:8]}"
    # A good answer, but late: each worker dies while it waits for it.
    slow.when(marker, Reply.json(repair_answer(GOOD_EXTRACTION), delay_s=60))
    tries = 2
    for redis_url in redis_url_for_tests(tmp_path / "redis"):
        with _service(tmp_path, "sqlite", mark=mark, redis_url=redis_url, slow_url=slow.url,
                      DUPLEX_MAX_JOB_CRASHES=str(tries)) as service:
            url = service.env["DATABASE_URL"]
            job_id = _run(_insert_job(url, task_text(marker), None))
            for n in range(1, tries + 1):
                wait_for(_asked_times(slow, marker, n), QUEUED_GRACE_S + 30,
                         f"try {n} never asked the slow model")
                service.workers[-1].kill()
                service.add_worker()  # takes the job once the dead worker's lease runs out
            job = _wait_final(url, job_id, 40)

    assert job.status == JobStatus.FAILED and job.failure_reason == FailureReason.INTERNAL_ERROR
    assert job.failure_message is not None
    assert f"without an outcome {tries} times" in job.failure_message, job.failure_message
    assert _asked(slow, marker) == tries
    assert job.crashes == tries


@pytest.mark.timeout(SERVICE_TIMEOUT_S)
def test_without_workers_the_in_process_queue_stops_a_poison_job_too(
    tmp_path: Path, mark: str, slow: FakeLLM,
) -> None:
    """No Redis: the API process runs the same job function; the default allows 3 crashes."""
    marker = f"E{uuid.uuid4().hex[:8]}"
    slow.when(marker, Reply.json(repair_answer(GOOD_EXTRACTION)))
    tries = Settings().max_job_crashes
    assert tries == 3
    with _service(tmp_path, "sqlite", mark=mark, redis_url=None, slow_url=slow.url) as service:
        url = service.env["DATABASE_URL"]
        job_id = _run(_insert_job(url, task_text(marker), POISON))
        job = _wait_final(url, job_id, tries * (QUEUED_GRACE_S + 10) + 20)
        time.sleep(QUEUED_GRACE_S + 2)
        later = _run(_load(url, job_id))

    assert job.status == JobStatus.FAILED and job.failure_reason == FailureReason.INTERNAL_ERROR
    assert _asked(slow, marker) == tries
    assert later.version == job.version


# --- the count, statement by statement ----------------------------------------------------------


@pytest.fixture
async def factory(migrated_db_url: str) -> AsyncIterator[Factory]:
    engine = await emptied_engine(migrated_db_url)
    try:
        yield make_sessionmaker(engine)
    finally:
        await engine.dispose()


async def _job(session: AsyncSession, job_id: str) -> Job:
    job = await repo.load_job(session, job_id=job_id)
    assert job is not None
    return job


async def test_claims_count_until_they_end_in_order(factory: Factory) -> None:
    async with factory() as session:
        job_id = (await repo.create_job(session, tenant="t", domain_id="d", task="x",
                                        now=T0)).id
        assert (await _job(session, job_id)).crashes == 0
        # A claim handed back (a transient fault, a shutdown) is no crash.
        assert await repo.claim_job(session, job_id=job_id, owner="a", lease_s=60, now=T0)
        assert (await _job(session, job_id)).crashes == 1
        assert await repo.release_job(session, job_id=job_id, owner="a", now=T0)
        assert (await _job(session, job_id)).crashes == 0
        # A worker that died: its claim stays counted when the next one takes over.
        assert await repo.claim_job(session, job_id=job_id, owner="a", lease_s=60, now=T0)
        later = T0 + timedelta(seconds=61)
        assert await repo.claim_job(session, job_id=job_id, owner="b", lease_s=60, now=later)
        assert (await _job(session, job_id)).crashes == 2
        # A handling that raised: back in the queue, counted, while below the limit.
        assert await end_crashed_claim(session, job_id=job_id, owner="a", max_crashes=3,
                                       failure_message="m", now=later) is None
        assert await end_crashed_claim(session, job_id=job_id, owner="b", max_crashes=3,
                                       failure_message="m", now=later) is JobStatus.QUEUED
        job = await _job(session, job_id)
        assert (job.status, job.crashes, job.lease_owner) == (JobStatus.QUEUED, 2, None)
        # The limit: failed with internal_error, and nothing claims it any more.
        assert not await fail_crashed_job(session, job_id=job_id, max_crashes=3,
                                          failure_message="m", now=later)
        assert await repo.claim_job(session, job_id=job_id, owner="c", lease_s=60, now=later)
        assert await end_crashed_claim(session, job_id=job_id, owner="c", max_crashes=3,
                                       failure_message="crashed 3 times",
                                       now=later) is JobStatus.FAILED
        job = await _job(session, job_id)
        assert (job.status, job.failure_reason, job.failure_message, job.crashes) == (
            JobStatus.FAILED, FailureReason.INTERNAL_ERROR, "crashed 3 times", 3)
        assert job.lease_owner is None and job.finished_at == later
        assert not await repo.claim_job(session, job_id=job_id, owner="d", lease_s=60, now=later)
        await session.commit()


async def test_a_job_left_by_dead_workers_fails_only_once_claimable(factory: Factory) -> None:
    async with factory() as session:
        job_id = (await repo.create_job(session, tenant="t", domain_id="d", task="x",
                                        now=T0)).id
        for n in range(2):
            assert await repo.claim_job(session, job_id=job_id, owner=f"w{n}", lease_s=60,
                                        now=T0 + timedelta(seconds=61 * n))
        # Still under w1's live lease: not failed under it, whatever the count.
        assert not await fail_crashed_job(session, job_id=job_id, max_crashes=2,
                                          failure_message="m", now=T0 + timedelta(seconds=70))
        expired = T0 + timedelta(seconds=200)
        assert not await fail_crashed_job(session, job_id=job_id, max_crashes=3,
                                          failure_message="m", now=expired)
        assert await fail_crashed_job(session, job_id=job_id, max_crashes=2,
                                      failure_message="died twice", now=expired)
        job = await _job(session, job_id)
        assert (job.status, job.failure_reason, job.failure_message) == (
            JobStatus.FAILED, FailureReason.INTERNAL_ERROR, "died twice")
        assert await repo.stale_jobs(session, now=expired) == []
        await session.commit()


async def test_a_job_finished_by_its_claim_counts_no_crash(factory: Factory) -> None:
    async with factory() as session:
        job_id = (await repo.create_job(session, tenant="t", domain_id="d", task="x")).id
        assert await repo.claim_job(session, job_id=job_id, owner="a", lease_s=60)
        assert await repo.finish_job(session, job_id=job_id, owner="a",
                                     status=JobStatus.SUCCEEDED, plan=["(noop)"])
        assert (await _job(session, job_id)).crashes == 0
        # The fast path holds its job without a claim, and hands it on: never below zero.
        held = (await repo.create_job(session, tenant="t", domain_id="d", task="x",
                                      lease_owner="fast", lease_s=60)).id
        assert await repo.release_job(session, job_id=held, owner="fast")
        assert (await _job(session, held)).crashes == 0
        await session.commit()
