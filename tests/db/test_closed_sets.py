"""Closed sets at the storage edge (issue 30, item 3): ``jobs.failure_reason``,
``attempts.kind``, ``attempts.extractor`` and ``attempts.failure_reason`` take their enum's
values and nothing else, on SQLite and (with DUPLEX_TEST_POSTGRES_URL set) on PostgreSQL; the
migration that adds the CHECKs (0009) keeps the rows written before it and refuses, naming them,
values outside the sets."""

from __future__ import annotations

import uuid
from datetime import UTC, datetime
from enum import StrEnum
from typing import Any

import pytest
from sqlalchemy import CheckConstraint, Connection, Table, inspect, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import async_sessionmaker, create_async_engine
from sqlalchemy.pool import NullPool
from support.db import run_sql

from app.db.enums import Extractor, FailureReason, RoundKind
from app.db.migrate import downgrade_to, schema_status, upgrade_to_head
from app.db.models import Attempt, Base, Job

BEFORE = "0008"
"""The revision before the closed sets."""
AT = datetime(2026, 12, 1, tzinfo=UTC)


async def _sql(url: str, *statements: tuple[str, dict[str, Any]]) -> list[Any]:
    """Past the ORM's enum types."""
    return await run_sql(create_async_engine(url, poolclass=NullPool), *statements)


def _job(job_id: str, *, status: str = "failed", reason: str | None = None
         ) -> tuple[str, dict[str, Any]]:
    return ("INSERT INTO jobs (id, tenant, domain_id, task, options, status, failure_reason, "
            "created_at, updated_at) VALUES (:id, 'acme', 'blocksworld', 'a task', '{}', "
            ":status, :reason, :at, :at)",
            {"id": job_id, "status": status, "reason": reason, "at": AT})


def _attempt(job_id: str, seq: int, *, kind: str = "fast", extractor: str | None = "rules",
             reason: str | None = None, system: str = "fast") -> tuple[str, dict[str, Any]]:
    return ("INSERT INTO attempts (id, job_id, seq, system, round, kind, extractor, outcome, "
            "failure_reason, started_at, finished_at) VALUES (:id, :job_id, :seq, :system, 0, "
            ":kind, :extractor, 'failed', :reason, :at, :at)",
            {"id": uuid.uuid4().hex, "job_id": job_id, "seq": seq, "system": system,
             "kind": kind, "extractor": extractor, "reason": reason, "at": AT})


def _model_checks() -> dict[str, set[str]]:
    return {table.name: {str(c.name) for c in table.constraints if isinstance(c, CheckConstraint)}
            for table in Base.metadata.sorted_tables if isinstance(table, Table)}


def _db_checks(connection: Connection) -> dict[str, set[str]]:
    inspector = inspect(connection)
    return {name: {str(c["name"]) for c in inspector.get_check_constraints(name)}
            for name in _model_checks()}


async def _db_check_names(url: str) -> dict[str, set[str]]:
    engine = create_async_engine(url, poolclass=NullPool)
    try:
        async with engine.connect() as connection:
            return await connection.run_sync(_db_checks)
    finally:
        await engine.dispose()


async def test_each_column_takes_every_value_of_its_enum_and_nothing_else(fresh_url: str) -> None:
    await upgrade_to_head(fresh_url)
    # Every member is stored: the migration's written-out sets are the code's enums (a member
    # added without a migration fails here).
    jobs = [_job(uuid.uuid4().hex, reason=str(reason)) for reason in FailureReason]
    job_id = uuid.uuid4().hex
    members: list[tuple[StrEnum, ...]] = [
        *((kind, Extractor.RULES, FailureReason.UNSOLVABLE) for kind in RoundKind),
        *((RoundKind.FAST, extractor, FailureReason.UNSOLVABLE) for extractor in Extractor),
        *((RoundKind.FAST, Extractor.RULES, reason) for reason in FailureReason)]
    attempts = [_attempt(job_id, seq, kind=str(kind), extractor=str(extractor), reason=str(reason))
                for seq, (kind, extractor, reason) in enumerate(members, 1)]
    nulls = _attempt(job_id, len(attempts) + 1, extractor=None, reason=None)
    await _sql(fresh_url, *jobs, _job(job_id, reason=None), *attempts, nulls)
    stored = await _sql(fresh_url, ("SELECT count(*) FROM attempts", {}))
    assert stored[0][0] == len(members) + 1

    outside = [("ck_jobs_failure_reason", _job(uuid.uuid4().hex, reason="gremlins")),
               ("ck_attempts_kind", _attempt(job_id, 900, kind="repair")),
               ("ck_attempts_extractor", _attempt(job_id, 901, extractor="human")),
               ("ck_attempts_failure_reason", _attempt(job_id, 902, reason="Unsolvable"))]
    for constraint, statement in outside:
        with pytest.raises(IntegrityError, match=constraint):
            await _sql(fresh_url, statement)


async def test_rows_read_back_as_enum_members(fresh_url: str) -> None:
    await upgrade_to_head(fresh_url)
    job_id = uuid.uuid4().hex
    await _sql(fresh_url, _job(job_id, reason="rounds_exhausted"),
               _attempt(job_id, 1, kind="llm_repair", extractor="llm", reason="invalid_plan",
                        system="slow"))
    engine = create_async_engine(fresh_url, poolclass=NullPool)
    try:
        async with async_sessionmaker(engine)() as session:
            job = await session.get_one(Job, job_id)
            attempt = (await session.scalars(select(Attempt).where(Attempt.job_id == job_id))).one()
    finally:
        await engine.dispose()
    assert job.failure_reason is FailureReason.ROUNDS_EXHAUSTED
    assert (attempt.kind, attempt.extractor, attempt.failure_reason) == (
        RoundKind.LLM_REPAIR, Extractor.LLM, FailureReason.INVALID_PLAN)
    assert attempt.kind is RoundKind.LLM_REPAIR and attempt.extractor is Extractor.LLM


async def test_the_migration_keeps_rows_and_constraints_written_before_it(fresh_url: str) -> None:
    await upgrade_to_head(fresh_url)
    await downgrade_to(fresh_url, BEFORE)
    first, second = uuid.uuid4().hex, uuid.uuid4().hex
    await _sql(fresh_url, _job(first, reason="rounds_exhausted"), _job(second, status="queued"),
               _attempt(first, 1, reason="invalid_extraction"),
               _attempt(first, 2, kind="llm_repair", extractor="llm", reason="slow_llm_error",
                        system="slow"),
               _attempt(second, 1, kind="execution_replan", extractor=None))
    query = ("SELECT j.id, j.failure_reason, a.seq, a.kind, a.extractor, a.failure_reason "
             "FROM jobs j JOIN attempts a ON a.job_id = j.id ORDER BY j.id, a.seq", {})
    before = [tuple(row) for row in await _sql(fresh_url, query)]

    await upgrade_to_head(fresh_url)

    assert (await schema_status(fresh_url)).up_to_date
    assert [tuple(row) for row in await _sql(fresh_url, query)] == before
    assert len(before) == 3
    # SQLite rebuilt both tables: the CHECKs they had (status, system, outcome, ...) came along.
    assert await _db_check_names(fresh_url) == _model_checks()
    for constraint, statement in [("ck_jobs_status", _job(uuid.uuid4().hex, status="lost")),
                                  ("ck_attempts_system", _attempt(first, 9, system="medium")),
                                  ("ck_attempts_kind", _attempt(first, 9, kind="repair"))]:
        with pytest.raises(IntegrityError, match=constraint):
            await _sql(fresh_url, statement)


async def test_values_outside_the_sets_stop_the_migration_naming_them(fresh_url: str) -> None:
    await upgrade_to_head(fresh_url)
    await downgrade_to(fresh_url, BEFORE)
    job_id = uuid.uuid4().hex
    # Before 0009 any string was taken: what a hand-written row or an old tool may have left.
    await _sql(fresh_url, _job(job_id, reason="gremlins"),
               _attempt(job_id, 1, kind="repair"), _attempt(job_id, 2, kind="repair"),
               _attempt(job_id, 3, extractor="human"), _attempt(job_id, 4))

    with pytest.raises(RuntimeError, match=(
            r"cannot upgrade to 0009: .*jobs\.failure_reason = 'gremlins' in 1 row\(s\); "
            r"attempts\.kind = 'repair' in 2 row\(s\); attempts\.extractor = 'human' in 1 "
            r"row\(s\)\. Correct or delete those rows")):
        await upgrade_to_head(fresh_url)

    assert (await schema_status(fresh_url)).current == BEFORE
    kinds = await _sql(fresh_url, ("SELECT kind FROM attempts ORDER BY seq", {}))
    assert [row[0] for row in kinds] == ["repair", "repair", "fast", "fast"]
    await _sql(fresh_url,
               ("UPDATE jobs SET failure_reason = 'internal_error'", {}),
               ("UPDATE attempts SET kind = 'llm_repair' WHERE kind = 'repair'", {}),
               ("UPDATE attempts SET extractor = NULL WHERE extractor = 'human'", {}))
    await upgrade_to_head(fresh_url)
    assert (await schema_status(fresh_url)).up_to_date
