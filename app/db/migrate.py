"""Apply the alembic migrations in code and report whether a database's schema is current.

``duplex migrate``, the API's and the worker's start-up call these (``ensure_schema`` is the
one start-up check); so does ``migrations/env.py`` (for the engine it migrates with), so the alembic CLI and
the service migrate the same way.

Alembic's command API is synchronous. Instead of a thread with its own event loop, the async
engine lends alembic one connection through ``run_sync`` (alembic's "connection sharing"
recipe): ``env.py`` finds it in ``config.attributes["connection"]`` and runs on it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Connection, event, text
from sqlalchemy.ext.asyncio import AsyncEngine, create_async_engine
from sqlalchemy.pool import ConnectionPoolEntry, NullPool

from app.db.session import SQLITE_BUSY_TIMEOUT_MS, is_sqlite, set_wal

POSTGRES_MIGRATION_LOCK = 0x6475706C6578  # "duplex" in ASCII
"""Advisory lock key: two processes starting at once migrate one after the other."""


class MigrationsNotFoundError(RuntimeError):
    """The ``migrations/`` folder (alembic's script location) cannot be found."""


class SchemaOutOfDateError(RuntimeError):
    """The database schema is older than the code: run ``duplex migrate``."""


@dataclass(frozen=True)
class SchemaStatus:
    current: str | None
    """The database's alembic revision; None for a database never migrated."""
    head: str | None
    """The newest revision in ``migrations/versions``."""
    up_to_date: bool


def migrations_dir(override: Path | None = None) -> Path:
    """Return the alembic script location, or raise MigrationsNotFoundError.

    The source tree's ``migrations/`` sits next to the ``app`` package: that holds for a
    checkout and for an editable install (the package is imported from the tree); else
    ``./migrations``. ``override`` (``Settings.migrations_dir``), when given, is used and
    nothing else.
    """
    if override is not None:
        # Named on purpose: never fall back silently to another folder.
        candidates = [Path(override)]
    else:
        candidates = [Path(__file__).resolve().parents[2] / "migrations", Path.cwd() / "migrations"]
    for candidate in candidates:
        if (candidate / "env.py").is_file():
            return candidate
    tried = ", ".join(str(c) for c in candidates)
    raise MigrationsNotFoundError(
        f"alembic migrations not found (tried {tried}); set DUPLEX_MIGRATIONS_DIR"
    )


def alembic_config(database_url: str, migrations: Path | None = None) -> Config:
    """Return an alembic Config made in code (no alembic.ini needed) for ``database_url``;
    ``migrations``: as ``migrations_dir``'s override."""
    config = Config()
    config.set_main_option("script_location", str(migrations_dir(migrations)))
    # Passed as an attribute, not as "sqlalchemy.url": ConfigParser would interpolate a '%'
    # in a URL-encoded password.
    config.attributes["database_url"] = database_url
    return config


def make_migration_engine(database_url: str) -> AsyncEngine:
    """Return an engine fit for running migrations on ``database_url``.

    On SQLite: foreign keys OFF (batch mode rebuilds a table by copy-drop-rename, and with them
    on, dropping ``jobs`` would cascade-delete every attempt), and the whole migration in one
    ``BEGIN IMMEDIATE`` transaction, so it is all-or-nothing and a second process starting at
    the same time waits instead of failing. NullPool: a migration needs one short connection.
    """
    engine = create_async_engine(database_url, poolclass=NullPool)
    if is_sqlite(database_url):
        event.listen(engine.sync_engine, "connect", _sqlite_migration_connect)
        event.listen(engine.sync_engine, "begin", _sqlite_begin_immediate)
    return engine


def _sqlite_migration_connect(
    dbapi_connection: Any, connection_record: ConnectionPoolEntry
) -> None:
    cursor = dbapi_connection.cursor()
    try:
        cursor.execute("PRAGMA foreign_keys=OFF")
        cursor.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
        set_wal(cursor)
    finally:
        cursor.close()
    # Let SQLAlchemy, not the sqlite3 module, decide where transactions begin (the module
    # would otherwise run DDL outside of any transaction).
    dbapi_connection.isolation_level = None


def _sqlite_begin_immediate(connection: Connection) -> None:
    connection.exec_driver_sql("BEGIN IMMEDIATE")


AlembicCommand = Callable[[Config, str], None]


def _run_locked(
    connection: Connection, config: Config, alembic_command: AlembicCommand, revision: str
) -> None:
    if connection.dialect.name == "postgresql":
        # Held until the transaction ends; the loser then sees the winner's alembic_version.
        connection.execute(
            text("SELECT pg_advisory_xact_lock(:key)"), {"key": POSTGRES_MIGRATION_LOCK}
        )
    config.attributes["connection"] = connection
    alembic_command(config, revision)


async def _run_command(database_url: str, alembic_command: AlembicCommand, revision: str,
                       migrations: Path | None) -> None:
    config = alembic_config(database_url, migrations)
    engine = make_migration_engine(database_url)
    try:
        async with engine.begin() as connection:
            await connection.run_sync(_run_locked, config, alembic_command, revision)
    finally:
        await engine.dispose()


async def upgrade_to_head(database_url: str, *, migrations: Path | None = None) -> None:
    """Apply every migration not yet applied to the database at ``database_url``."""
    await _run_command(database_url, command.upgrade, "head", migrations)


async def downgrade_to(database_url: str, revision: str, *,
                       migrations: Path | None = None) -> None:
    """Revert migrations down to ``revision`` ("base" for an empty schema)."""
    await _run_command(database_url, command.downgrade, revision, migrations)


def _status(connection: Connection, config: Config) -> SchemaStatus:
    heads = ScriptDirectory.from_config(config).get_heads()
    current_heads = MigrationContext.configure(connection).get_current_heads()
    head = heads[0] if len(heads) == 1 else None
    current = current_heads[0] if len(current_heads) == 1 else None
    return SchemaStatus(
        current=current,
        head=head,
        up_to_date=bool(heads) and set(current_heads) == set(heads),
    )


async def schema_status(database_url: str, *, migrations: Path | None = None) -> SchemaStatus:
    """Return the database's revision, the newest one, and whether they agree."""
    config = alembic_config(database_url, migrations)
    engine = create_async_engine(database_url, poolclass=NullPool)
    try:
        async with engine.connect() as connection:
            return await connection.run_sync(_status, config)
    finally:
        await engine.dispose()


async def ensure_schema(database_url: str, *, migrations: Path | None = None) -> None:
    """Make sure the schema is current before serving or working: the embedded SQLite default
    migrates itself; a shared PostgreSQL is migrated on purpose, so an old one raises
    SchemaOutOfDateError."""
    status = await schema_status(database_url, migrations=migrations)
    if status.up_to_date:
        return
    if not is_sqlite(database_url):
        raise SchemaOutOfDateError(
            f"the database schema is at {status.current or 'nothing'}, the code needs "
            f"{status.head}: run 'duplex migrate' first")
    await upgrade_to_head(database_url, migrations=migrations)
