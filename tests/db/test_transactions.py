"""Whole transactions of synchronous work from async code: in a worker thread on an SQLite
file, through ``run_sync`` on PostgreSQL; committed at the end, rolled back on an error."""

from __future__ import annotations

import threading
from collections.abc import AsyncIterator
from pathlib import Path

import pytest
from conftest import emptied_engine
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.db import repo
from app.db.errors import IdempotencyKeyTakenError
from app.db.models import Job
from app.db.session import (
    make_engine,
    make_sessionmaker,
    make_sync_engine,
    make_sync_sessionmaker,
)
from app.db.unit_of_work import Transactions


@pytest.fixture
async def setup(migrated_db_url: str) -> AsyncIterator[tuple[Transactions, str]]:
    database_url = migrated_db_url
    engine = await emptied_engine(database_url)
    sync_engine = make_sync_engine(database_url)
    sessions = make_sessionmaker(engine)
    try:
        yield Transactions(sessions, make_sync_sessionmaker(sync_engine) if sync_engine else None), \
            database_url
    finally:
        if sync_engine is not None:
            sync_engine.dispose()
        await engine.dispose()


async def _count_jobs(database_url: str) -> int:
    engine = make_engine(database_url)
    try:
        async with make_sessionmaker(engine)() as session:
            return int((await session.scalar(select(func.count()).select_from(Job))) or 0)
    finally:
        await engine.dispose()


async def test_work_is_committed_and_its_result_returned(
    setup: tuple[Transactions, str],
) -> None:
    transactions, url = setup
    threads: list[str] = []

    def create(session: Session, *, task: str) -> Job:
        threads.append(threading.current_thread().name)
        return repo.create_job.sync(session, tenant="t", domain_id="blocksworld", task=task)

    job = await transactions.run(create, task="stack b1 on b2")
    assert job.task == "stack b1 on b2" and job.version == 1  # readable after the commit
    # SQLite files run in a worker thread, PostgreSQL on the event loop's thread.
    assert (threads[0] != threading.current_thread().name) is url.startswith("sqlite")
    engine = make_engine(url)
    try:
        async with make_sessionmaker(engine)() as session:
            stored = await repo.load_job(session, job_id=job.id)
    finally:
        await engine.dispose()
    assert stored is not None and stored.task == "stack b1 on b2"


async def test_an_error_rolls_everything_back(setup: tuple[Transactions, str]) -> None:
    transactions, url = setup

    def create_then_fail(session: Session) -> None:
        repo.create_job.sync(session, tenant="t", domain_id="blocksworld", task="lost")
        raise RuntimeError("the work failed after its INSERT")

    with pytest.raises(RuntimeError, match="after its INSERT"):
        await transactions.run(create_then_fail)
    assert await _count_jobs(url) == 0


async def test_typed_errors_cross_the_thread(setup: tuple[Transactions, str]) -> None:
    transactions, url = setup
    await transactions.run(repo.create_job.sync, tenant="t", domain_id="b", task="x",
                           idempotency_key="k1")
    with pytest.raises(IdempotencyKeyTakenError):
        await transactions.run(repo.create_job.sync, tenant="t", domain_id="b", task="x",
                               idempotency_key="k1")
    assert await _count_jobs(url) == 1


def test_sync_engine_only_for_sqlite_files(tmp_path: Path) -> None:
    assert make_sync_engine("postgresql+asyncpg://u@127.0.0.1:5/db") is None
    assert make_sync_engine("sqlite+aiosqlite:///:memory:") is None
    engine = make_sync_engine(f"sqlite+aiosqlite:///{tmp_path / 'x.db'}")
    assert engine is not None
    try:
        with engine.connect() as connection:
            # The same settings as the async engine's connections.
            assert connection.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
            assert connection.exec_driver_sql("PRAGMA foreign_keys").scalar() == 1
    finally:
        engine.dispose()
