"""The repository functions against a real database: a SQLite file, and PostgreSQL when
DUPLEX_TEST_POSTGRES_URL names a server (a fresh database is created for this module and
dropped afterwards)."""

from __future__ import annotations

import asyncio
import itertools
from collections.abc import AsyncIterator
from datetime import UTC, datetime, timedelta, timezone
from pathlib import Path
from typing import Any

import pytest
from conftest import emptied_engine
from sqlalchemy import event, insert, inspect, select, text
from sqlalchemy.exc import IntegrityError, InvalidRequestError
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db import repo
from app.db.cursor import Cursor, InvalidCursorError, encode_cursor
from app.db.enums import AttemptOutcome, FailureReason, JobStatus, System
from app.db.errors import DomainExistsError, IdempotencyKeyTakenError, JobNotFoundError
from app.db.models import ApiKey, Attempt, Base, Job
from app.db.repo.function import RepoFunction
from app.db.session import is_sqlite, make_engine, make_sessionmaker
from app.planning.model.diagnostics import Diagnostic, Severity

T0 = datetime(2026, 1, 2, 3, 4, 5, 678901, tzinfo=UTC)

Factory = async_sessionmaker[AsyncSession]


@pytest.fixture
async def factory(migrated_db_url: str) -> AsyncIterator[Factory]:
    """A session factory on an emptied database."""
    engine = await emptied_engine(migrated_db_url)
    try:
        yield make_sessionmaker(engine)
    finally:
        await engine.dispose()


async def _new_job(
    factory: Factory,
    tenant: str = "acme",
    *,
    domain_id: str = "blocksworld",
    now: datetime | None = None,
    idempotency_key: str | None = None,
    observation: Any | None = None,
    options: dict[str, Any] | None = None,
    webhook_url: str | None = None,
) -> Job:
    async with factory() as session:
        job = await repo.create_job(
            session,
            tenant=tenant,
            domain_id=domain_id,
            task="stack b1 on b2",
            now=now,
            idempotency_key=idempotency_key,
            observation=observation,
            options=options,
            webhook_url=webhook_url,
            webhook_secret=None if webhook_url is None else "s3cret",
        )
        await session.commit()
        return job


async def _load(factory: Factory, job_id: str) -> Job:
    async with factory() as session:
        job = await repo.load_job(session, job_id=job_id)
        assert job is not None
        return job


async def test_job_round_trips_json_and_aware_utc_timestamps(factory: Factory) -> None:
    plus_two = timezone(timedelta(hours=2))
    created = T0.astimezone(plus_two)
    observation = {"init": [{"predicate": "on", "args": ["b1", "b2"]}], "note": "ünïcode"}
    job = await _new_job(factory, observation=observation, options={"wait": 5}, now=created)
    loaded = await _load(factory, job.id)
    assert len(loaded.id) == 32 and int(loaded.id, 16) >= 0
    assert loaded.observation == observation and loaded.options == {"wait": 5}
    assert loaded.status is JobStatus.QUEUED and loaded.system is None
    assert loaded.created_at == T0 and loaded.created_at.tzinfo is not None
    assert loaded.created_at.utcoffset() == timedelta(0)
    assert loaded.plan is None and loaded.version == 1 and loaded.rounds_used == 0
    async with factory() as session:
        # JSON None is SQL NULL (none_as_null), so "IS NULL" finds it.
        found = await session.scalar(select(Job.id).where(Job.plan.is_(None), Job.id == job.id))
        assert found == job.id


async def test_naive_datetime_is_refused(factory: Factory) -> None:
    with pytest.raises(Exception, match="naive datetime"):
        await _new_job(factory, now=datetime(2026, 1, 1, 12, 0))


async def test_another_tenants_job_is_invisible(factory: Factory) -> None:
    job = await _new_job(factory, tenant="acme")
    async with factory() as session:
        assert await repo.get_job(session, job_id=job.id, tenant="other") is None
        assert (await repo.get_job(session, job_id=job.id, tenant="acme")) is not None
        assert (await repo.list_jobs(session, tenant="other")).jobs == []
        assert await repo.request_cancel(session, job_id=job.id, tenant="other") is None
        await session.commit()
    assert (await _load(factory, job.id)).status is JobStatus.QUEUED


async def test_idempotency_key_is_unique_per_tenant(factory: Factory) -> None:
    first = await _new_job(factory, tenant="acme", idempotency_key="k-1")
    with pytest.raises(IdempotencyKeyTakenError):
        await _new_job(factory, tenant="acme", idempotency_key="k-1")
    other = await _new_job(factory, tenant="other", idempotency_key="k-1")
    assert other.id != first.id
    # Jobs without a key never collide (NULLs are distinct in a UNIQUE constraint).
    await _new_job(factory, tenant="acme")
    await _new_job(factory, tenant="acme")
    async with factory() as session:
        found = await repo.find_job_by_idempotency_key(
            session, tenant="acme", idempotency_key="k-1"
        )
        assert found is not None and found.id == first.id
        assert len((await repo.list_jobs(session, tenant="acme")).jobs) == 3


async def test_concurrent_posts_with_one_idempotency_key_make_one_job(factory: Factory) -> None:
    async def post() -> str:
        try:
            return (await _new_job(factory, idempotency_key="retry-me")).id
        except IdempotencyKeyTakenError:
            return "taken"

    results = await asyncio.gather(*(post() for _ in range(4)))
    assert sorted(results).count("taken") == 3
    async with factory() as session:
        assert len((await repo.list_jobs(session, tenant="acme")).jobs) == 1


async def test_attempt_seq_is_unique_under_concurrent_inserts(factory: Factory) -> None:
    job = await _new_job(factory)

    async def add(round_no: int) -> int:
        async with factory() as session:
            attempt = await repo.add_attempt(
                session,
                job_id=job.id,
                system=System.SLOW,
                round=round_no,
                kind="llm_repair",
                outcome=AttemptOutcome.FAILED,
                failure_reason=FailureReason.UNSOLVABLE,
            )
            await session.commit()
            return attempt.seq

    seqs = await asyncio.gather(*(add(n) for n in range(1, 9)))
    assert sorted(seqs) == list(range(1, 9))
    async with factory() as session:
        attempts = await repo.list_attempts(session, job.id)
        assert [a.seq for a in attempts] == list(range(1, 9))
        assert await repo.count_attempts(session, job_id=job.id) == 8
        # The UNIQUE(job_id, seq) constraint refuses a duplicate made behind add_attempt's back.
        with pytest.raises(IntegrityError):
            await session.execute(
                insert(Attempt).values(
                    job_id=job.id,
                    seq=3,
                    system=System.FAST,
                    round=0,
                    kind="fast",
                    outcome=AttemptOutcome.FAILED,
                )
            )


async def test_a_transaction_appending_several_rows_locks_the_job_once(factory: Factory) -> None:
    job = await _new_job(factory)
    engine = factory.kw["bind"].sync_engine
    locks: list[str] = []

    def count_locks(conn: Any, cursor: Any, statement: str, *args: Any) -> None:
        if "FOR UPDATE" in statement:
            locks.append(statement)

    event.listen(engine, "before_cursor_execute", count_locks)
    try:
        async def round_of_history(round_no: int) -> tuple[int, int]:
            async with factory() as session:
                revision = await repo.add_revision(session, job_id=job.id, source="mapper",
                                                   pddl=f"(define (problem p{round_no}))")
                attempt = await repo.add_attempt(
                    session, job_id=job.id, system=System.SLOW, round=round_no,
                    kind="llm_repair", outcome=AttemptOutcome.FAILED, revision_id=revision.id)
                await session.commit()
                return revision.seq, attempt.seq

        seqs = await asyncio.gather(*(round_of_history(n) for n in range(1, 7)))
    finally:
        event.remove(engine, "before_cursor_execute", count_locks)
    assert sorted(r for r, _ in seqs) == sorted(a for _, a in seqs) == list(range(1, 7))
    # PostgreSQL: one FOR UPDATE a transaction, however many rows it appends (SQLite's single
    # writer needs none).
    expected = 0 if engine.dialect.name == "sqlite" else 6
    assert len(locks) == expected

    # A transaction that has updated the job already holds its row: no FOR UPDATE at all.
    locks.clear()
    event.listen(engine, "before_cursor_execute", count_locks)
    try:
        async with factory() as session:
            assert await repo.claim_job(session, job_id=job.id, owner="w", lease_s=60)
            attempt = await repo.add_attempt(session, job_id=job.id, system=System.SLOW,
                                             round=7, kind="llm_repair",
                                             outcome=AttemptOutcome.FAILED)
            await session.commit()
        async with factory() as session:  # a new transaction locks again
            await repo.add_attempt(session, job_id=job.id, system=System.SLOW, round=8,
                                   kind="llm_repair", outcome=AttemptOutcome.FAILED)
            await session.commit()
    finally:
        event.remove(engine, "before_cursor_execute", count_locks)
    assert attempt.seq == 7
    assert len(locks) == (0 if engine.dialect.name == "sqlite" else 1)


@pytest.fixture
def pings(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The checkout pings sent (SELECT 1 on asyncpg's simple query protocol)."""
    import asyncpg

    sent: list[str] = []
    plain_execute = asyncpg.Connection.execute

    async def record(self: Any, query: str, *args: Any, **kwargs: Any) -> Any:
        if query == "SELECT 1":
            sent.append(query)
        return await plain_execute(self, query, *args, **kwargs)

    monkeypatch.setattr(asyncpg.Connection, "execute", record)
    return sent


async def _backend_pid(engine: Any) -> int:
    async with engine.connect() as connection:
        return int((await connection.execute(text("SELECT pg_backend_pid()"))).scalar_one())


async def test_a_pooled_connection_the_server_dropped_is_replaced_unseen(
    migrated_db_url: str, pings: list[str],
) -> None:
    if is_sqlite(migrated_db_url):
        pytest.skip("PostgreSQL's pool: SQLite connects to a file")
    engine, admin = make_engine(migrated_db_url), make_engine(migrated_db_url)
    try:
        first = await _backend_pid(engine)
        # The pool keeps it; the server drops it, as a restart would.
        async with admin.connect() as connection:
            await connection.execute(text("SELECT pg_terminate_backend(:pid)"), {"pid": first})
        await asyncio.sleep(0.2)
        pings.clear()
        # Back in the pool for less than the ping window: the checkout sees the closed socket
        # without a ping, and connects anew.
        second = await _backend_pid(engine)
        assert second != first
        assert pings == []
    finally:
        await engine.dispose()
        await admin.dispose()


async def test_only_a_connection_idle_past_the_window_is_pinged(
    migrated_db_url: str, pings: list[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    if is_sqlite(migrated_db_url):
        pytest.skip("PostgreSQL's pool: SQLite connects to a file")
    from app.db import session as db_session

    monkeypatch.setattr(db_session, "POSTGRES_PING_AFTER_IDLE_S", 0.3)
    engine = make_engine(migrated_db_url)
    try:
        first = await _backend_pid(engine)  # a new connection: no ping
        assert await _backend_pid(engine) == first  # just returned: trusted
        assert pings == []
        await asyncio.sleep(0.4)
        assert await _backend_pid(engine) == first  # idle past the window: pinged, alive
        assert pings == ["SELECT 1"]
    finally:
        await engine.dispose()


async def test_history_of_an_unknown_job_is_refused(factory: Factory) -> None:
    async with factory() as session:
        with pytest.raises(JobNotFoundError):
            await repo.add_attempt(
                session,
                job_id="0" * 32,
                system=System.FAST,
                round=0,
                kind="fast",
                outcome=AttemptOutcome.FAILED,
            )


async def test_two_claimers_one_wins(factory: Factory) -> None:
    jobs = [await _new_job(factory) for _ in range(3)]

    async def claim(job_id: str, owner: str) -> bool:
        async with factory() as session:
            won = await repo.claim_job(session, job_id=job_id, owner=owner, lease_s=60)
            await session.commit()
            return won

    for job in jobs:
        results = await asyncio.gather(*(claim(job.id, f"worker-{n}") for n in range(3)))
        assert sorted(results) == [False, False, True]
        winner = f"worker-{results.index(True)}"
        loaded = await _load(factory, job.id)
        assert loaded.status is JobStatus.RUNNING and loaded.lease_owner == winner
        assert loaded.started_at is not None and loaded.lease_expires_at is not None


async def test_lease_expiry_lets_another_worker_take_over(factory: Factory) -> None:
    job = await _new_job(factory, now=T0)
    async with factory() as session:
        assert await repo.claim_job(session, job_id=job.id, owner="a", lease_s=30, now=T0)
        in_lease, after_lease = T0 + timedelta(seconds=10), T0 + timedelta(seconds=31)
        assert await repo.renew_lease(session, job_id=job.id, owner="a", lease_s=30, now=in_lease)
        # Renewed at +10 s: valid until +40 s.
        assert not await repo.claim_job(
            session, job_id=job.id, owner="b", lease_s=30, now=after_lease
        )
        assert [j.id for j in await repo.stale_jobs(session, now=after_lease)] == []
        expired = T0 + timedelta(seconds=41)
        assert [j.id for j in await repo.stale_jobs(session, now=expired)] == [job.id]
        assert await repo.claim_job(session, job_id=job.id, owner="b", lease_s=30, now=expired)
        # The first worker learns it lost the job and may not finish it.
        assert not await repo.renew_lease(
            session, job_id=job.id, owner="a", lease_s=30, now=expired
        )
        assert not await repo.finish_job(
            session, job_id=job.id, owner="a", status=JobStatus.SUCCEEDED, now=expired
        )
        finished = await repo.finish_job(
            session,
            job_id=job.id,
            owner="b",
            status=JobStatus.FAILED,
            system=System.SLOW,
            failure_reason=FailureReason.ROUNDS_EXHAUSTED,
            rounds_used=4,
            now=expired,
        )
        await session.commit()
    # The row comes back as updated (the API answers with it without reading it again).
    assert finished is not None and finished.id == job.id
    assert finished.status is JobStatus.FAILED and finished.rounds_used == 4
    assert finished.lease_owner is None and finished.version > job.version
    loaded = await _load(factory, job.id)
    assert loaded.version == finished.version
    assert loaded.status is JobStatus.FAILED and loaded.failure_reason == "rounds_exhausted"
    assert loaded.lease_owner is None and loaded.finished_at == T0 + timedelta(seconds=41)
    assert loaded.started_at == T0  # the first claim's start is kept


async def test_finishing_refreshes_the_sessions_own_copy_of_the_job(factory: Factory) -> None:
    # The slow system loads a job, then finishes it in the same session: what it reads from
    # its copy afterwards must be the final state, not the one it loaded.
    job = await _new_job(factory, now=T0)
    async with factory() as session:
        assert await repo.claim_job(session, job_id=job.id, owner="w", lease_s=60, now=T0)
        held = await repo.load_job(session, job_id=job.id)
        assert held is not None and held.status is JobStatus.RUNNING
        finished = await repo.finish_job(session, job_id=job.id, owner="w",
                                         status=JobStatus.SUCCEEDED, plan=["(pick-up b1)"], now=T0)
        assert finished is not None and finished is not held
        # Expired: its next read loads the row again (in async code, an explicit refresh).
        assert inspect(held).expired
        await session.refresh(held)
        assert (held.status, held.plan) == (JobStatus.SUCCEEDED, ["(pick-up b1)"])
        assert held.version == finished.version and held.lease_owner is None
        await session.commit()


async def test_stale_jobs_waits_out_the_queued_grace(factory: Factory) -> None:
    job = await _new_job(factory, now=T0)
    async with factory() as session:
        soon, later = T0 + timedelta(seconds=5), T0 + timedelta(seconds=60)
        assert await repo.stale_jobs(session, now=soon, queued_grace_s=30) == []
        assert [j.id for j in await repo.stale_jobs(session, now=later, queued_grace_s=30)] == [
            job.id
        ]


async def test_every_state_change_bumps_version(factory: Factory) -> None:
    job = await _new_job(factory, now=T0)
    versions = [(job.version, job.updated_at)]

    async def step(action: str) -> None:
        now = T0 + timedelta(seconds=len(versions))
        async with factory() as session:
            if action == "claim":
                assert await repo.claim_job(session, job_id=job.id, owner="w", lease_s=60, now=now)
            elif action == "renew":
                assert await repo.renew_lease(
                    session, job_id=job.id, owner="w", lease_s=60, now=now
                )
            elif action == "progress":
                assert await repo.record_progress(
                    session, job_id=job.id, owner="w", rounds_used=1, system=System.SLOW, now=now
                )
            elif action == "cancel":
                assert await repo.request_cancel(session, job_id=job.id, tenant="acme", now=now)
            elif action == "finish":
                assert await repo.finish_job(
                    session,
                    job_id=job.id,
                    owner="w",
                    status=JobStatus.SUCCEEDED,
                    plan=["(pick-up b1)"],
                    plan_words=["pick up b1"],
                    plan_cost=1.0,
                    planner_config="lama-first",
                    now=now,
                )
            await session.commit()
        loaded = await _load(factory, job.id)
        versions.append((loaded.version, loaded.updated_at))

    for action in ("claim", "renew", "progress", "cancel", "finish"):
        await step(action)
    numbers = [v for v, _ in versions]
    # A lease renewal is invisible to clients: same version (ETag) and updated_at.
    assert numbers == [1, 2, 2, 3, 4, 5]
    assert versions[2][1] == versions[1][1]
    assert all(a[1] < b[1] for a, b in itertools.pairwise(versions[2:]))
    done = await _load(factory, job.id)
    assert done.cancel_requested and done.status is JobStatus.SUCCEEDED
    assert done.plan == ["(pick-up b1)"] and done.plan_cost == 1.0 and done.rounds_used == 1
    async with factory() as session:
        # A final state is never overwritten, and a no-op changes no version.
        assert not await repo.finish_job(session, job_id=job.id, status=JobStatus.FAILED)
        assert not await repo.claim_job(session, job_id=job.id, owner="x", lease_s=60)
        cancelled = await repo.request_cancel(session, job_id=job.id, tenant="acme")
        assert cancelled is not None and cancelled.version == 5
        with pytest.raises(ValueError, match="not a final status"):
            await repo.finish_job(session, job_id=job.id, status=JobStatus.RUNNING)


async def test_cancel_of_a_queued_job_means_it_never_starts(factory: Factory) -> None:
    job = await _new_job(factory)
    async with factory() as session:
        cancelled = await repo.request_cancel(session, job_id=job.id, tenant="acme")
        assert cancelled is not None and cancelled.status is JobStatus.CANCELLED
        assert cancelled.failure_reason == FailureReason.CANCELLED and cancelled.finished_at
        assert not await repo.claim_job(session, job_id=job.id, owner="w", lease_s=60)
        assert await repo.stale_jobs(session) == []


async def test_release_puts_a_job_back_in_the_queue(factory: Factory) -> None:
    job = await _new_job(factory)
    async with factory() as session:
        assert await repo.claim_job(session, job_id=job.id, owner="w", lease_s=60)
        assert not await repo.release_job(session, job_id=job.id, owner="someone-else")
        assert await repo.release_job(session, job_id=job.id, owner="w")
        loaded = await repo.load_job(session, job_id=job.id)
        assert (
            loaded is not None and loaded.status is JobStatus.QUEUED and loaded.lease_owner is None
        )
        assert await repo.claim_job(session, job_id=job.id, owner="v", lease_s=60)


async def test_cursor_pagination_is_stable_across_pages(factory: Factory) -> None:
    # Three jobs share a timestamp: the id breaks the tie.
    stamps = [
        T0,
        T0,
        T0,
        T0 + timedelta(seconds=1),
        T0 + timedelta(seconds=2),
        T0 + timedelta(seconds=3),
        T0 + timedelta(microseconds=1),
    ]
    made = [await _new_job(factory, now=stamp) for stamp in stamps]
    await _new_job(factory, tenant="other", now=T0)
    expected = [j.id for j in sorted(made, key=lambda j: (j.created_at, j.id), reverse=True)]

    seen: list[str] = []
    cursor = None
    async with factory() as session:
        page = await repo.list_jobs(session, tenant="acme", limit=3)
        seen += [j.id for j in page.jobs]
        cursor = page.next_cursor
    # A job created between page requests does not shift the pages that follow.
    await _new_job(factory, now=T0 + timedelta(hours=1))
    while cursor is not None:
        async with factory() as session:
            page = await repo.list_jobs(session, tenant="acme", limit=3, cursor=cursor)
        assert len(page.jobs) <= 3
        seen += [j.id for j in page.jobs]
        cursor = page.next_cursor
    assert seen == expected

    async with factory() as session:
        with pytest.raises(InvalidCursorError):
            await repo.list_jobs(session, tenant="acme", cursor="not-a-cursor")
        with pytest.raises(ValueError, match="limit"):
            await repo.list_jobs(session, tenant="acme", limit=0)
        # A cursor past the oldest job gives an empty last page.
        oldest = await repo.load_job(session, job_id=expected[-1])
        assert oldest is not None
        last = encode_cursor(Cursor(oldest.created_at, oldest.id))
        assert await repo.list_jobs(session, tenant="acme", cursor=last) == repo.JobPage([], None)


async def test_list_jobs_filters_by_status_and_domain(factory: Factory) -> None:
    a = await _new_job(factory, domain_id="blocksworld")
    b = await _new_job(factory, domain_id="grippers")
    async with factory() as session:
        assert await repo.claim_job(session, job_id=b.id, owner="w", lease_s=60)
        await session.commit()
        running = await repo.list_jobs(session, tenant="acme", status=JobStatus.RUNNING)
        grippers = await repo.list_jobs(session, tenant="acme", domain_id="grippers")
        queued_bw = await repo.list_jobs(
            session, tenant="acme", status=JobStatus.QUEUED, domain_id="blocksworld"
        )
    assert [j.id for j in running.jobs] == [b.id]
    assert [j.id for j in grippers.jobs] == [b.id]
    assert [j.id for j in queued_bw.jobs] == [a.id]


async def test_attempts_come_with_calls_diagnostics_and_revision(factory: Factory) -> None:
    job = await _new_job(factory)
    problem = "(define (problem p) (:domain blocksworld) (:objects b1) (:init) (:goal (and)))"
    async with factory() as session:
        first = await repo.add_revision(session, job_id=job.id, source="mapper", pddl=problem)
        second = await repo.add_revision(
            session,
            job_id=job.id,
            source="repair_round_1",
            round=1,
            pddl=problem + " ",
            parent_id=first.id,
        )
        attempt = await repo.add_attempt(
            session,
            job_id=job.id,
            system=System.FAST,
            round=0,
            kind="fast",
            extractor="rules",
            outcome=AttemptOutcome.FAILED,
            failure_reason=FailureReason.UNSOLVABLE,
            extraction={"objects": [], "init": [], "goal": []},
            planner_outcome="unsolvable",
            planner_output={"exit_code": 11, "stdout": "..."},
            revision_id=second.id,
            timings={"solve_s": 0.12},
        )
        await repo.add_llm_call(
            session,
            job_id=job.id,
            attempt_id=attempt.id,
            purpose="extract",
            model="small",
            base_url="http://127.0.0.1:9/v1",
            messages=[{"role": "user", "content": "hi"}],
            response_format="json_schema",
            raw_response='{"objects": []}',
            parsed={"objects": []},
            prompt_tokens=120,
            completion_tokens=8,
            latency_s=0.5,
        )
        diagnostics = [
            Diagnostic(
                level=3,
                code="goal_unreachable",
                message="(on b1 b2) unreachable",
                subject=("(on b1 b2)",),
                suggest=("(clear b2)", "(holding b1)"),
            ),
            Diagnostic(level=1, code="name_case", message="B1 -> b1", severity=Severity.INFO),
        ]
        await repo.add_diagnostics(
            session, job_id=job.id, attempt_id=attempt.id, diagnostics=diagnostics
        )
        await repo.add_diagnostics(
            session, job_id=job.id, diagnostics=[Diagnostic(level=0, code="job", message="m")]
        )
        await session.commit()
    assert (first.seq, second.seq) == (1, 2)

    async with factory() as session:
        attempts = await repo.list_attempts(session, job.id)
        repeat = await repo.find_revision_by_text(session, job_id=job.id, pddl=problem)
        revisions = await repo.list_revisions(session, job_id=job.id)
        every = await repo.list_job_diagnostics(session, job_id=job.id)
    # Read after the session closed: everything was loaded eagerly.
    (stored,) = attempts
    assert stored.seq == 1 and stored.system is System.FAST and stored.outcome == "failed"
    assert stored.revision is not None and stored.revision.source == "repair_round_1"
    assert [c.prompt_tokens for c in stored.llm_calls] == [120]
    assert stored.llm_calls[0].parsed == {"objects": []}
    assert [d.code for d in stored.diagnostics] == ["goal_unreachable", "name_case"]
    assert stored.diagnostics[0].subject == ["(on b1 b2)"]
    # Root-cause suggestions are kept as facts; a diagnostic without any stores none.
    assert stored.diagnostics[0].suggest == ["(clear b2)", "(holding b1)"]
    assert stored.diagnostics[1].suggest is None
    assert stored.planner_output == {"exit_code": 11, "stdout": "..."}
    assert repeat is not None and repeat.id == first.id
    assert [(r.id, r.seq, r.parent_id) for r in revisions] == [
        (first.id, 1, None), (second.id, 2, first.id)]
    assert len(revisions[0].sha256) == 64 and revisions[0].sha256 != revisions[1].sha256
    assert len(every) == 3


async def test_plan_attempts_are_the_succeeded_ones_with_that_plan_newest_first(
    factory: Factory,
) -> None:
    job = await _new_job(factory)
    problem = "(define (problem p) (:domain blocksworld) (:objects b1) (:init) (:goal (and)))"
    plan, other = ["(pick-up b1)", "(stack b1 b2)"], ["(pick-up b2)"]
    async with factory() as session:
        revision = await repo.add_revision(session, job_id=job.id, source="mapper", pddl=problem)
        made = [
            await repo.add_attempt(session, job_id=job.id, system=System.FAST, round=0,
                                   kind="fast", outcome=outcome, plan=found,
                                   revision_id=revision.id if with_revision else None)
            for outcome, found, with_revision in [
                (AttemptOutcome.SUCCEEDED, plan, True),
                (AttemptOutcome.FAILED, plan, True),  # found it, then failed validation
                (AttemptOutcome.SUCCEEDED, other, True),
                (AttemptOutcome.SUCCEEDED, plan, False),
                (AttemptOutcome.SUCCEEDED, [], True),  # an empty plan is a plan, not a match
            ]
        ]
        await repo.add_llm_call(
            session, job_id=job.id, attempt_id=made[0].id, purpose="extract", model="small",
            base_url="http://127.0.0.1:9/v1", messages=[{"role": "user", "content": "hi"}],
            response_format="json_schema", raw_response="{}", parsed={}, prompt_tokens=1,
            completion_tokens=1, latency_s=0.1,
        )
        await session.commit()

    async with factory() as session:
        found = await repo.list_plan_attempts(session, job_id=job.id, plan=tuple(plan),
                                              with_revisions=True)
        none = await repo.list_plan_attempts(session, job_id=job.id, plan=["(pick-up b9)"])
    async with factory() as session:  # its own identity map: the loads above are not seen
        bare = await repo.list_plan_attempts(session, job_id=job.id, plan=plan)
    assert [a.id for a in found] == [made[3].id, made[0].id] and none == []
    # Read after the session closed: the revision was loaded, the LLM calls were not.
    assert found[0].revision is None
    assert found[1].revision is not None and found[1].revision.pddl == problem
    with pytest.raises(InvalidRequestError, match="lazy='raise'"):
        _ = found[1].llm_calls
    # Without revisions (a progress report): the same attempts, their revision ids only.
    assert [(a.id, a.revision_id) for a in bare] == [(made[3].id, None), (made[0].id, revision.id)]
    with pytest.raises(InvalidRequestError, match="lazy='raise'"):
        _ = bare[1].revision


async def test_api_key_secret_is_shown_once_and_stored_hashed(factory: Factory) -> None:
    async with factory() as session:
        assert not await repo.has_active_api_keys(session)
        key, secret = await repo.create_api_key(session, tenant="acme", name="ci", is_admin=True)
        await session.commit()
    assert secret.startswith("dpx_") and key.prefix == secret[:8] and len(secret) > 40
    async with factory() as session:
        stored = (await session.scalars(select(ApiKey))).one()
        assert secret not in {stored.key_hash, stored.prefix + stored.key_hash}
        assert len(stored.key_hash) == 64
        found = await repo.find_api_key(session, secret)
        assert found is not None and found.tenant == "acme" and found.is_admin
        assert await repo.find_api_key(session, secret + "x") is None
        assert await repo.has_active_api_keys(session)
        assert await repo.revoke_api_key(session, key_id=key.id)
        assert not await repo.revoke_api_key(session, key_id=key.id)
        await session.commit()
        assert await repo.find_api_key(session, secret) is None
        assert not await repo.has_active_api_keys(session)
        assert [k.id for k in await repo.list_api_keys(session, tenant="acme")] == [key.id]


async def test_registered_domains_are_tenant_scoped(factory: Factory) -> None:
    async with factory() as session:
        await repo.add_domain(session, domain_id="shared", title="S", pddl="(define)", yaml="id: s")
        await repo.add_domain(
            session,
            domain_id="mine",
            title="M",
            pddl="(define)",
            yaml="id: m",
            tenant="acme",
            created_by="key-1",
        )
        await session.commit()
        with pytest.raises(DomainExistsError):  # ids are per tenant, and among shared ones
            await repo.add_domain(session, domain_id="shared", title="X", pddl="", yaml="")
    async with factory() as session:
        assert [d.id for d in await repo.list_domains(session, tenant="acme")] == ["mine", "shared"]
        assert [d.id for d in await repo.list_domains(session, tenant="other")] == ["shared"]
        assert await repo.get_domain(session, domain_id="mine", tenant="other") is None
        mine = await repo.get_domain(session, domain_id="mine", tenant="acme")
        assert mine is not None and mine.created_by == "key-1"
        assert not await repo.delete_domain(session, domain_id="mine", tenant="other")
        assert await repo.delete_domain(session, domain_id="mine", tenant="acme")
        await session.commit()
        assert await repo.get_domain(session, domain_id="mine", tenant="acme") is None


async def test_webhook_deliveries_are_recorded(factory: Factory) -> None:
    job = await _new_job(factory, webhook_url="https://example.invalid/hook")
    async with factory() as session:
        first = await repo.add_webhook_delivery(
            session,
            job_id=job.id,
            url="https://example.invalid/hook",
            attempt_no=1,
            payload_sha256="a" * 64,
            error="connection refused",
        )
        await repo.add_webhook_delivery(
            session,
            job_id=job.id,
            url="https://example.invalid/hook",
            attempt_no=2,
            payload_sha256="a" * 64,
            status_code=204,
        )
        await session.commit()
        deliveries = await repo.list_webhook_deliveries(session, job_id=job.id)
    assert [(d.attempt_no, d.status_code) for d in deliveries] == [(1, None), (2, 204)]
    assert deliveries[0].id == first and deliveries[0].error == "connection refused"


def test_every_repository_function_is_written_once_on_a_session() -> None:
    # The package's rule: one synchronous body on a Session, its AsyncSession face generated.
    callables = {name: getattr(repo, name) for name in repo.__all__
                 if callable(getattr(repo, name)) and not isinstance(getattr(repo, name), type)}
    faces = {name: f for name, f in callables.items() if isinstance(f, RepoFunction)}
    assert set(callables) - set(faces) == {"hash_secret", "pddl_sha256"}
    for name, face in faces.items():
        assert face.sync.__code__.co_varnames[0] == "session", name
        assert face.__doc__ is None or face.__doc__ == face.sync.__doc__, name


async def test_foreign_keys_are_enforced(factory: Factory) -> None:
    async with factory() as session:
        with pytest.raises(IntegrityError):
            await repo.add_llm_call(
                session, job_id="f" * 32, purpose="extract", model="m", base_url="u", messages=[]
            )


async def test_sqlite_engine_settings(tmp_path: Path) -> None:
    engine = make_engine(f"sqlite+aiosqlite:///{tmp_path / 'settings.db'}")
    try:
        async with engine.connect() as connection:
            pragmas = {
                name: (await connection.exec_driver_sql(f"PRAGMA {name}")).scalar()
                for name in ("foreign_keys", "journal_mode", "busy_timeout")
            }
    finally:
        await engine.dispose()
    assert pragmas == {"foreign_keys": 1, "journal_mode": "wal", "busy_timeout": 30_000}


async def test_in_memory_sqlite_keeps_one_database_across_sessions() -> None:
    engine = make_engine("sqlite+aiosqlite://")
    try:
        async with engine.begin() as connection:
            await connection.run_sync(Base.metadata.create_all)
        factory = make_sessionmaker(engine)
        job = await _new_job(factory)
        assert (await _load(factory, job.id)).id == job.id
    finally:
        await engine.dispose()
