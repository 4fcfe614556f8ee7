"""Engines and session factories for SQLite (embedded default) and PostgreSQL (production).

No module-level engine: the process's resources object owns the one it makes, and disposes of it.
"""

from __future__ import annotations

import sqlite3
import time
from typing import Any

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.exc import DisconnectionError
from sqlalchemy.ext.asyncio import (
    AsyncEngine,
    AsyncSession,
    async_sessionmaker,
    create_async_engine,
)
from sqlalchemy.orm import Session, sessionmaker
from sqlalchemy.pool import ConnectionPoolEntry, PoolProxiedConnection, StaticPool

SQLITE_BUSY_TIMEOUT_MS = 30_000
"""How long a SQLite writer waits for another's lock before "database is locked": the API and
in-process workers share one file, and their transactions are short, so waiting beats failing."""

POSTGRES_POOL_SIZE = 10
POSTGRES_MAX_OVERFLOW = 10
POSTGRES_POOL_RECYCLE_S = 1800
"""Recycle connections before typical server/proxy idle cut-offs drop them under us."""
POSTGRES_PING_AFTER_IDLE_S = 0.5
"""A pooled connection idle longer than this is pinged at checkout; one back in the pool for
less is trusted, as HikariCP's alive-bypass window does (500 ms there too). A server that
closed the connection meanwhile is seen without a ping (``_check_on_checkout``)."""

_RETURNED_AT = "duplex.returned_at"
"""``ConnectionPoolEntry.info`` key: when the connection was made or last checked in."""


def is_sqlite(database_url: str) -> bool:
    return make_url(database_url).get_backend_name() == "sqlite"


def _is_memory_sqlite(database_url: str) -> bool:
    database = make_url(database_url).database
    return database in (None, "", ":memory:") or "mode=memory" in database


def make_engine(database_url: str, *, echo: bool = False) -> AsyncEngine:
    """Return an async engine for ``database_url`` (``sqlite+aiosqlite`` or
    ``postgresql+asyncpg``), with the connection settings each backend needs."""
    if not is_sqlite(database_url):
        postgres = create_async_engine(
            database_url,
            echo=echo,
            pool_size=POSTGRES_POOL_SIZE,
            max_overflow=POSTGRES_MAX_OVERFLOW,
            pool_recycle=POSTGRES_POOL_RECYCLE_S,
        )
        # A restarted server or a dropped connection costs one retry, not an error.
        pool_events = postgres.sync_engine
        event.listen(pool_events, "connect", _note_returned)
        event.listen(pool_events, "checkin", _note_returned)
        event.listen(pool_events, "checkout", _check_on_checkout)
        return postgres
    kwargs: dict[str, Any] = {
        # sqlite3's own busy handler (seconds); the PRAGMA below sets the same for clarity.
        "connect_args": {"timeout": SQLITE_BUSY_TIMEOUT_MS / 1000},
    }
    if _is_memory_sqlite(database_url):
        # Each new connection to :memory: is a new empty database: share one connection.
        kwargs["poolclass"] = StaticPool
    engine = create_async_engine(database_url, echo=echo, **kwargs)
    event.listen(engine.sync_engine, "connect", _sqlite_on_connect)
    return engine


def _note_returned(dbapi_connection: Any, connection_record: ConnectionPoolEntry) -> None:
    connection_record.info[_RETURNED_AT] = time.monotonic()


def _check_on_checkout(dbapi_connection: Any, connection_record: ConnectionPoolEntry,
                       connection_proxy: PoolProxiedConnection) -> None:
    """Make sure a pooled PostgreSQL connection is alive before lending it out; raise
    DisconnectionError when it is not (the pool drops it and connects anew).

    A server that ends a connection (restart, crash, ``pg_terminate_backend``) closes its
    socket, and asyncpg marks the connection closed as soon as the event loop reads that: no
    round trip is needed to see it. A connection that sat idle longer than
    ``POSTGRES_PING_AFTER_IDLE_S`` is pinged as well, for drops nobody announced (a proxy or a
    firewall cutting idle links). The ping is SELECT 1 on the simple query protocol, one round
    trip (SQLAlchemy's ``pool_pre_ping`` on asyncpg wraps its ping in BEGIN and ROLLBACK);
    asyncpg fails on the empty query's answer, which carries no command tag."""
    if dbapi_connection.driver_connection.is_closed():
        raise DisconnectionError("the server closed the pooled connection")
    returned_at = connection_record.info.get(_RETURNED_AT)
    if returned_at is not None and time.monotonic() - returned_at < POSTGRES_PING_AFTER_IDLE_S:
        return
    try:
        dbapi_connection.run_async(lambda connection: connection.execute("SELECT 1"))
    except Exception as exc:
        raise DisconnectionError(f"the pooled connection is gone: {exc}") from exc


def make_sync_engine(database_url: str) -> Engine | None:
    """A synchronous engine (the standard library's sqlite3) on the same SQLite file as
    ``make_engine``'s, for transactions run whole in a worker thread; None for PostgreSQL and
    for in-memory SQLite (another connection there is another, empty database)."""
    if not is_sqlite(database_url) or _is_memory_sqlite(database_url):
        return None
    url = make_url(database_url).set(drivername="sqlite+pysqlite")
    engine = create_engine(url, connect_args={"timeout": SQLITE_BUSY_TIMEOUT_MS / 1000})
    event.listen(engine, "connect", _sqlite_on_connect)
    return engine


WAL_RETRY_S = 0.01


def set_wal(cursor: Any) -> None:
    """Put the SQLite database in WAL mode (it stays so: later calls change nothing).

    Switching a database that is still in rollback mode needs it to itself for a moment. While
    another connection writes it (a migration in another process, on a fresh file), SQLite
    answers "database is locked" at once, without waiting in its busy handler, since that
    wait could deadlock. So this waits itself, in short steps, up to the busy timeout.
    """
    deadline = time.monotonic() + SQLITE_BUSY_TIMEOUT_MS / 1000
    while True:
        try:
            cursor.execute("PRAGMA journal_mode=WAL")
            return
        except sqlite3.OperationalError as exc:
            if "locked" not in str(exc) or time.monotonic() >= deadline:
                raise
        time.sleep(WAL_RETRY_S)


def _sqlite_on_connect(dbapi_connection: Any, connection_record: ConnectionPoolEntry) -> None:
    """Turn on foreign keys (off by default in SQLite), WAL (readers never block the writer)
    and a busy timeout, on every new connection."""
    cursor = dbapi_connection.cursor()
    try:
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
        set_wal(cursor)
        # Safe with WAL (a power cut may lose the last commits, never corrupts the file) and
        # avoids an fsync per commit.
        cursor.execute("PRAGMA synchronous=NORMAL")
    finally:
        cursor.close()


def make_sync_sessionmaker(engine: Engine) -> sessionmaker[Session]:
    """The synchronous twin of ``make_sessionmaker``."""
    return sessionmaker(engine, expire_on_commit=False)


def make_sessionmaker(engine: AsyncEngine) -> async_sessionmaker[AsyncSession]:
    """Return the session factory for ``engine``. Objects stay readable after commit
    (``expire_on_commit=False``), since async code cannot lazy-load them again."""
    return async_sessionmaker(engine, expire_on_commit=False)
