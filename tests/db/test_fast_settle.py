"""The fast path's final write (``settle_fast``) against a real database: what it stores, and
on PostgreSQL that a finish goes as one statement without BEGIN and COMMIT, with the step by
step write as the fallback (the job no longer the caller's, a concurrent append taking the
seq, an attempt too large for one statement)."""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator, Iterator
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from typing import Any

import asyncpg
import pytest
from conftest import emptied_engine
from sqlalchemy import event, select, text
from sqlalchemy.ext.asyncio import AsyncEngine, AsyncSession, async_sessionmaker
from support.slow import GOOD_EXTRACTION as EXTRACTION
from support.slow import TASK

from app.config import BUILTIN_DOMAINS_DIR
from app.db import repo
from app.db.enums import JobStatus
from app.db.errors import SeqTakenError
from app.db.models import Attempt as AttemptRow
from app.db.models import DiagnosticRow, Job, LlmCall, ProblemRevision, new_id
from app.db.repo import finish_with_history
from app.db.session import make_engine, make_sessionmaker, make_sync_engine, make_sync_sessionmaker
from app.db.unit_of_work import Transactions
from app.llm.records import LLMCallRecord
from app.outcomes import Extractor, FailureReason, RoundKind, System
from app.pipeline.evaluate import PlannerBudget, evaluate_extraction
from app.pipeline.records import Attempt
from app.pipeline.store import settle_fast, settle_fast_attempt
from app.planning.domains.spec import load_domain_dir
from app.planning.downward.solve import SolverLimits
from app.planning.grounding import TaskSource
from app.planning.model.diagnostics import Diagnostic, Severity

OWNER = "api-test"


@pytest.fixture(scope="module")
def solved() -> Attempt:
    """A fast attempt as the fast path leaves it: checked, mapped, planned, validated, with
    its LLM call."""
    spec = load_domain_dir(BUILTIN_DOMAINS_DIR / "blocksworld")
    call = LLMCallRecord(
        model="fast", base_url="http://llm.test/v1",
        messages=({"role": "user", "content": "b1 is on b2; put b2 on b1"},),
        response_format="json_schema", raw_response=json.dumps(EXTRACTION), parsed=EXTRACTION,
        parse_error=None, prompt_tokens=120, completion_tokens=60, latency_s=0.2, retries=0,
        status_code=200, error=None, started_at=datetime.now(UTC),
    )
    start = Attempt(system=System.FAST, round=0, kind=RoundKind.FAST, extractor=Extractor.LLM, model="fast",
                    llm_calls=(call,), timings={"extract_s": 0.2})
    attempt = evaluate_extraction(spec, start, EXTRACTION, source=TaskSource(TASK),
                                  budget=PlannerBudget(limits=SolverLimits(time_limit_s=20)))
    assert attempt.succeeded, attempt.failure_message
    return attempt


@dataclass
class Setup:
    transactions: Transactions
    sessions: async_sessionmaker[AsyncSession]
    engine: AsyncEngine
    url: str

    @property
    def postgres(self) -> bool:
        return self.engine.dialect.name == "postgresql"


@pytest.fixture
async def setup(migrated_db_url: str) -> AsyncIterator[Setup]:
    engine = await emptied_engine(migrated_db_url)
    sync_engine = make_sync_engine(migrated_db_url)
    sessions = make_sessionmaker(engine)
    transactions = Transactions(sessions,
                                make_sync_sessionmaker(sync_engine) if sync_engine else None)
    try:
        yield Setup(transactions, sessions, engine, migrated_db_url)
    finally:
        if sync_engine is not None:
            sync_engine.dispose()
        await engine.dispose()


async def _held_job(setup: Setup, owner: str = OWNER) -> str:
    job_id = new_id()
    await setup.transactions.run(repo.create_job.sync, tenant="t", domain_id="blocksworld",
                                 task="b1 is on b2; put b2 on b1", lease_owner=owner,
                                 lease_s=60, job_id=job_id)
    return job_id


@pytest.fixture
def statements(setup: Setup) -> Iterator[list[str]]:
    """The SQL statements the engine sends while the test runs (cursor executions)."""
    sent: list[str] = []

    def record(conn: Any, cursor: Any, statement: str, *args: Any) -> None:
        sent.append(statement)

    event.listen(setup.engine.sync_engine, "before_cursor_execute", record)
    yield sent
    event.remove(setup.engine.sync_engine, "before_cursor_execute", record)


def _content(row: Any, *skip: str) -> dict[str, Any]:
    """A stored row's columns, less its ids and clocks (new on every write)."""
    ignored = {"id", "job_id", "attempt_id", "revision_id", "created_at", "started_at",
               "finished_at", *skip}
    return {c.key: getattr(row, c.key) for c in row.__table__.columns if c.key not in ignored}


async def _stored(setup: Setup, job_id: str) -> dict[str, Any]:
    """Everything stored for the job: its row and its history, in order."""
    async with setup.sessions() as session:
        job = (await session.execute(select(Job).where(Job.id == job_id))).scalar_one()
        attempts = (await session.scalars(select(AttemptRow).where(AttemptRow.job_id == job_id)
                                          .order_by(AttemptRow.seq))).all()
        revisions = (await session.scalars(select(ProblemRevision)
                                           .where(ProblemRevision.job_id == job_id)
                                           .order_by(ProblemRevision.seq))).all()
        calls = (await session.scalars(select(LlmCall).where(LlmCall.job_id == job_id))).all()
        diagnostics = (await session.scalars(select(DiagnosticRow)
                                             .where(DiagnosticRow.job_id == job_id)
                                             .order_by(DiagnosticRow.seq))).all()
        attempt_ids = {a.id for a in attempts}
        links_hold = (all(a.revision_id in {r.id for r in revisions} for a in attempts)
                      and all(c.attempt_id in attempt_ids for c in calls)
                      and all(d.attempt_id in attempt_ids for d in diagnostics))
    return {
        "job": _content(job, "updated_at", "lease_expires_at"),
        "attempts": [_content(a) for a in attempts],
        "revisions": [_content(r) for r in revisions],
        "llm_calls": [_content(c) for c in calls],
        "diagnostics": [_content(d) for d in diagnostics],
        "links_hold": links_hold,
    }


async def test_a_finish_stores_what_the_step_by_step_write_stores(
    setup: Setup, solved: Attempt,
) -> None:
    warned = replace(solved, diagnostics=(
        Diagnostic(1, "unused_object", "b3 is in no fact", Severity.WARNING, ("b3",)),
        Diagnostic(2, "note", "a second one"),
    ))
    one, steps = await _held_job(setup), await _held_job(setup)
    finished = await settle_fast(setup.transactions, job_id=one, attempt=warned, owner=OWNER)
    by_steps = await setup.transactions.run(settle_fast_attempt, job_id=steps, attempt=warned,
                                            owner=OWNER)
    assert finished is not None and by_steps is not None
    assert finished.status is JobStatus.SUCCEEDED and finished.plan == list(solved.plan)
    assert finished.lease_owner is None and finished.version == 2
    stored, expected = await _stored(setup, one), await _stored(setup, steps)
    assert stored == expected
    assert stored["links_hold"]
    assert [a["seq"] for a in stored["attempts"]] == [1]
    assert [r["seq"] for r in stored["revisions"]] == [1]
    assert [d["code"] for d in stored["diagnostics"]] == ["unused_object", "note"]
    assert len(stored["llm_calls"]) == 1


async def test_on_postgresql_a_finish_is_one_statement_without_a_transaction(
    setup: Setup, solved: Attempt, statements: list[str], monkeypatch: pytest.MonkeyPatch,
) -> None:
    if not setup.postgres:
        pytest.skip("SQLite runs the write step by step in a worker thread")
    job_id = await _held_job(setup)
    # BEGIN, COMMIT and a checkout ping go as simple queries, past SQLAlchemy's cursor.
    simple: list[str] = []
    plain_execute = asyncpg.Connection.execute

    async def record(self: asyncpg.Connection, query: str, *args: Any, **kwargs: Any) -> Any:
        simple.append(query)
        return await plain_execute(self, query, *args, **kwargs)

    monkeypatch.setattr(asyncpg.Connection, "execute", record)
    statements.clear()
    finished = await settle_fast(setup.transactions, job_id=job_id, attempt=solved, owner=OWNER)
    assert finished is not None and finished.status is JobStatus.SUCCEEDED
    assert len(statements) == 1 and statements[0].lstrip().startswith("WITH")
    assert set(simple) <= {"SELECT 1"}  # no BEGIN, no COMMIT: a checkout ping at most
    # Committed: another connection sees the job finished and its history.
    engine = make_engine(setup.url)
    try:
        async with engine.connect() as connection:
            seen = (await connection.execute(text(
                "SELECT status, (SELECT COUNT(*) FROM attempts WHERE job_id = :id), "
                "(SELECT COUNT(*) FROM llm_calls WHERE job_id = :id) FROM jobs WHERE id = :id"),
                {"id": job_id})).one()
    finally:
        await engine.dispose()
    assert tuple(seen) == ("succeeded", 1, 1)


async def test_a_job_no_longer_the_callers_keeps_its_state_and_gets_the_attempt(
    setup: Setup, solved: Attempt,
) -> None:
    job_id = await _held_job(setup, owner="worker-b")  # taken over: not this API's any more
    finished = await settle_fast(setup.transactions, job_id=job_id, attempt=solved, owner=OWNER)
    assert finished is None
    stored = await _stored(setup, job_id)
    assert stored["job"]["status"] is JobStatus.RUNNING
    assert stored["job"]["lease_owner"] == "worker-b" and stored["job"]["version"] == 1
    assert [a["seq"] for a in stored["attempts"]] == [1] and stored["links_hold"]
    assert len(stored["llm_calls"]) == 1


async def test_a_cancelled_attempt_finishes_the_job_cancelled(
    setup: Setup, solved: Attempt,
) -> None:
    cancelled = replace(solved, failure_reason=FailureReason.CANCELLED, failure_message="gone",
                        plan=(), plan_words=(), validation=None)
    job_id = await _held_job(setup)
    finished = await settle_fast(setup.transactions, job_id=job_id, attempt=cancelled,
                                 owner=OWNER)
    assert finished is not None and finished.status is JobStatus.CANCELLED
    assert finished.failure_reason == "cancelled" and finished.plan is None
    stored = await _stored(setup, job_id)
    assert [a["outcome"] for a in stored["attempts"]] == ["failed"]


async def test_a_failed_attempt_hands_the_job_on(setup: Setup, solved: Attempt) -> None:
    failed = replace(solved, failure_reason=FailureReason.UNSOLVABLE, failure_message="no plan",
                     plan=(), plan_words=(), validation=None)
    job_id = await _held_job(setup)
    assert await settle_fast(setup.transactions, job_id=job_id, attempt=failed,
                             owner=OWNER) is None
    stored = await _stored(setup, job_id)
    assert stored["job"]["status"] is JobStatus.QUEUED and stored["job"]["lease_owner"] is None
    assert stored["job"]["system"] == "fast" and len(stored["attempts"]) == 1


async def test_an_attempt_too_large_for_one_statement_is_written_step_by_step(
    setup: Setup, solved: Attempt, statements: list[str],
) -> None:
    many = tuple(Diagnostic(1, "note", f"note {n}", Severity.INFO)
                 for n in range(finish_with_history.MAX_DIAGNOSTICS + 1))
    job_id = await _held_job(setup)
    statements.clear()
    finished = await settle_fast(setup.transactions, job_id=job_id,
                                 attempt=replace(solved, diagnostics=many), owner=OWNER)
    assert finished is not None and finished.status is JobStatus.SUCCEEDED
    stored = await _stored(setup, job_id)
    assert len(stored["diagnostics"]) == len(many) and stored["links_hold"]
    if setup.postgres:
        assert not any(s.lstrip().startswith("WITH") for s in statements)


async def test_a_seq_taken_while_the_statement_waited_is_written_again_step_by_step(
    setup: Setup, solved: Attempt, monkeypatch: pytest.MonkeyPatch,
) -> None:
    if not setup.postgres:
        pytest.skip("PostgreSQL's row locks and snapshots; SQLite has one writer at a time")
    job_id = await _held_job(setup)
    raised: list[BaseException] = []
    one_statement = finish_with_history.finish_with_history

    def watched(*args: Any, **kwargs: Any) -> Any:
        try:
            return one_statement(*args, **kwargs)
        except Exception as exc:
            raised.append(exc)
            raise

    monkeypatch.setattr(finish_with_history, "finish_with_history", watched)
    other = await asyncpg.connect(setup.url.replace("postgresql+asyncpg", "postgresql"))
    try:
        # Another appender holds the job's row and adds attempt 1; the settle starts, takes
        # its snapshot, and waits for the row.
        appending = other.transaction()
        await appending.start()
        await other.execute("SELECT id FROM jobs WHERE id = $1 FOR UPDATE", job_id)
        await other.execute(
            "INSERT INTO attempts (id, job_id, seq, system, round, kind, outcome, started_at, "
            "finished_at) VALUES ($1, $2, 1, 'slow', 1, 'llm_repair', 'failed', now(), now())",
            new_id(), job_id)
        settling = asyncio.ensure_future(
            settle_fast(setup.transactions, job_id=job_id, attempt=solved, owner=OWNER))
        for _ in range(250):
            # Inside a transaction the statistics views hold still unless cleared.
            await other.execute("SELECT pg_stat_clear_snapshot()")
            waiting = await other.fetchval(
                "SELECT COUNT(*) FROM pg_stat_activity WHERE wait_event_type = 'Lock' "
                "AND query LIKE 'WITH finished%'")
            if waiting:
                break
            await asyncio.sleep(0.02)
        assert waiting == 1 and not settling.done()
        await appending.commit()
        finished = await asyncio.wait_for(settling, 30)
    finally:
        await other.close()
    assert [type(exc) for exc in raised] == [SeqTakenError]
    assert finished is not None and finished.status is JobStatus.SUCCEEDED
    stored = await _stored(setup, job_id)
    assert [(a["seq"], a["kind"]) for a in stored["attempts"]] == [(1, "llm_repair"),
                                                                   (2, "fast")]
    assert len(stored["llm_calls"]) == 1 and len(stored["revisions"]) == 1


async def test_run_one_statement_commits_on_both_backends(setup: Setup) -> None:
    job_id = new_id()
    job = await setup.transactions.run_one_statement(
        repo.create_job.sync, tenant="t", domain_id="blocksworld", task="x", job_id=job_id)
    assert job.id == job_id
    engine = make_engine(setup.url)
    try:
        async with engine.connect() as connection:
            count = (await connection.execute(text("SELECT COUNT(*) FROM jobs WHERE id = :id"),
                                              {"id": job_id})).scalar_one()
    finally:
        await engine.dispose()
    assert count == 1
