"""Migrations: ``upgrade head`` on a fresh database gives exactly the schema the models declare,
on SQLite and (with DUPLEX_TEST_POSTGRES_URL set) on PostgreSQL."""

from __future__ import annotations

import asyncio
import os
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest
from alembic.autogenerate import compare_metadata
from alembic.runtime.migration import MigrationContext
from sqlalchemy import Connection, inspect
from sqlalchemy.ext.asyncio import create_async_engine
from sqlalchemy.pool import NullPool

from app.config import Settings
from app.db.migrate import (
    MigrationsNotFoundError,
    SchemaOutOfDateError,
    downgrade_to,
    ensure_schema,
    migrations_dir,
    schema_status,
    upgrade_to_head,
)
from app.db.models import Base
from app.db.session import set_wal

REPO = Path(__file__).resolve().parents[2]
TABLES = {
    "api_keys",
    "attempts",
    "diagnostics",
    "domain_versions",
    "domains",
    "jobs",
    "llm_calls",
    "problem_revisions",
    "webhook_deliveries",
}


async def _inspect(url: str, probe: Any) -> Any:
    engine = create_async_engine(url, poolclass=NullPool)
    try:
        async with engine.connect() as connection:
            return await connection.run_sync(probe)
    finally:
        await engine.dispose()


def _differences(connection: Connection) -> list[Any]:
    context = MigrationContext.configure(
        connection, opts={"compare_type": True, "compare_server_default": True}
    )
    return list(compare_metadata(context, Base.metadata))


def _tables(connection: Connection) -> set[str]:
    return set(inspect(connection).get_table_names())


async def test_upgrade_head_gives_the_models_schema(fresh_url: str) -> None:
    before = await schema_status(fresh_url)
    assert before.current is None and before.head is not None and not before.up_to_date

    await upgrade_to_head(fresh_url)

    after = await schema_status(fresh_url)
    assert after.current == after.head == before.head and after.up_to_date
    assert await _inspect(fresh_url, _tables) == TABLES | {"alembic_version"}
    assert await _inspect(fresh_url, _differences) == []


async def test_models_differing_from_migrations_are_detected(fresh_url: str) -> None:
    # The comparison the test above relies on does find a difference when there is one.
    await upgrade_to_head(fresh_url)

    def drop_an_index(connection: Connection) -> list[Any]:
        connection.exec_driver_sql("DROP INDEX ix_jobs_tenant_domain_id")
        return _differences(connection)

    differences = await _inspect(fresh_url, drop_an_index)
    assert [d[0] for d in differences] == ["add_index"]


async def test_concurrent_upgrades_apply_once(fresh_url: str) -> None:
    # Two processes starting at once (API and worker): one migrates, the other waits and finds
    # the schema current.
    await asyncio.gather(*(upgrade_to_head(fresh_url) for _ in range(3)))
    await upgrade_to_head(fresh_url)

    def versions(connection: Connection) -> list[Any]:
        return list(connection.exec_driver_sql("SELECT version_num FROM alembic_version"))

    status = await schema_status(fresh_url)
    assert status.up_to_date
    assert [row[0] for row in await _inspect(fresh_url, versions)] == [status.head]


def test_switching_a_new_file_to_wal_waits_for_a_writer(tmp_path: Path) -> None:
    # SQLite answers "locked" at once, busy timeout or not, when a database in rollback mode is
    # switched to WAL while another connection writes it: what made concurrent first
    # migrations fail now and then. set_wal waits for the writer instead.
    path = tmp_path / "fresh.db"
    holding, release = threading.Event(), threading.Event()

    def writer() -> None:
        connection = sqlite3.connect(path, isolation_level=None)
        connection.execute("CREATE TABLE t (x INTEGER)")
        connection.execute("BEGIN IMMEDIATE")
        connection.execute("INSERT INTO t VALUES (1)")
        holding.set()
        release.wait(5)
        connection.execute("COMMIT")
        connection.close()

    thread = threading.Thread(target=writer)
    thread.start()
    assert holding.wait(5)
    connection = sqlite3.connect(path, isolation_level=None, timeout=30)
    cursor = connection.cursor()
    with pytest.raises(sqlite3.OperationalError, match="locked"):
        cursor.execute("PRAGMA journal_mode=WAL")  # what SQLite does by itself
    threading.Timer(0.3, release.set).start()
    started = time.monotonic()
    set_wal(cursor)
    assert time.monotonic() - started >= 0.25
    assert cursor.execute("PRAGMA journal_mode").fetchone() == ("wal",)
    connection.close()
    thread.join(5)


async def test_downgrade_to_base_and_up_again(fresh_url: str) -> None:
    await upgrade_to_head(fresh_url)
    await downgrade_to(fresh_url, "base")
    assert await _inspect(fresh_url, _tables) == {"alembic_version"}
    assert not (await schema_status(fresh_url)).up_to_date
    await upgrade_to_head(fresh_url)
    assert (await schema_status(fresh_url)).up_to_date


async def test_ensure_schema_migrates_sqlite_and_refuses_an_old_postgresql(fresh_url: str) -> None:
    # The start-up check (serve, keys, the app's lifespan): the embedded SQLite migrates
    # itself, a shared PostgreSQL is left as it is and named out of date.
    if fresh_url.startswith("sqlite"):
        await ensure_schema(fresh_url)
        assert (await schema_status(fresh_url)).up_to_date
    else:
        with pytest.raises(SchemaOutOfDateError, match=r"is at nothing, the code needs \w+: "
                           r"run 'duplex migrate' first"):
            await ensure_schema(fresh_url)
        assert (await schema_status(fresh_url)).current is None
        await upgrade_to_head(fresh_url)
    await ensure_schema(fresh_url)  # current: nothing to do on either backend


async def test_a_failed_migration_leaves_nothing_behind(fresh_url: str) -> None:
    # A stray "jobs" table makes the initial migration fail after it created api_keys and
    # domains: those must be rolled back with it (SQLite included: BEGIN IMMEDIATE).
    def make_stray_table(connection: Connection) -> None:
        connection.exec_driver_sql("CREATE TABLE jobs (id INTEGER)")
        connection.commit()

    await _inspect(fresh_url, make_stray_table)
    with pytest.raises(Exception, match=r"(?i)jobs"):
        await upgrade_to_head(fresh_url)
    assert await _inspect(fresh_url, _tables) == {"jobs"}
    assert (await schema_status(fresh_url)).current is None


def test_alembic_command_line_agrees(tmp_path: Path) -> None:
    # The alembic.ini at the repository root drives the same env.py: upgrade, then "check"
    # (autogenerate finds nothing to do).
    env = {**os.environ, "DUPLEX_DATABASE_URL": f"sqlite+aiosqlite:///{tmp_path / 'cli.db'}"}
    for args in (["upgrade", "head"], ["check"]):
        done = subprocess.run(
            [sys.executable, "-m", "alembic", "-c", str(REPO / "alembic.ini"), *args],
            cwd=REPO,
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )
        assert done.returncode == 0, done.stderr
    assert "No new upgrade operations detected" in done.stdout + done.stderr


def test_migrations_are_found_from_the_package_not_the_working_directory(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    # Located next to the imported package (a checkout or an editable install), wherever the
    # process was started.
    monkeypatch.chdir(tmp_path)
    assert migrations_dir() == REPO / "migrations"


def test_migrations_dir_override(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("DUPLEX_MIGRATIONS_DIR", str(tmp_path))
    override = Settings(cache_dir=None).migrations_dir
    assert override == tmp_path
    with pytest.raises(MigrationsNotFoundError, match="DUPLEX_MIGRATIONS_DIR"):
        migrations_dir(override)
    (tmp_path / "env.py").write_text("")
    assert migrations_dir(override) == tmp_path
