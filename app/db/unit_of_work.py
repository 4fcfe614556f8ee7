"""A unit of database work: run as one transaction from async code (``Transactions``), and
the job rows that transaction holds locked (``lock_job``, ``note_updated``).

With aiosqlite every statement is several hand-offs between the event loop and the driver's
thread (open a cursor, execute, fetch, close), each a thread wake-up. On an SQLite file the
work instead runs whole in a worker thread on the standard library's driver: one hand-off for
the transaction. That is what makes the fast path's final write cheap (perf/RESULTS.md).
Elsewhere (PostgreSQL, in-memory SQLite) it runs in an async session through ``run_sync``.
Either way it commits at the end and rolls back on an exception.

A unit that is one statement needs no transaction around it on PostgreSQL: the statement is
atomic by itself. ``run_one_statement`` sends it in autocommit mode, which spares the BEGIN and
COMMIT round trips (the fast path's final write is such a statement).

History rows take their ``seq`` from the job's highest so far. On PostgreSQL two transactions
could compute the same one, so an appender locks the job's row first. A transaction takes that
lock once: its first append does, or an UPDATE of the job did already, since an UPDATE locks
the row it changes until the transaction ends. SQLite needs none of this: it has one writer at
a time.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Concatenate, ParamSpec, TypeVar

from sqlalchemy import select
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker
from sqlalchemy.orm import Session, sessionmaker

from app.db.errors import JobNotFoundError
from app.db.models import Job

P = ParamSpec("P")
T = TypeVar("T")


class Transactions:
    def __init__(self, sessions: async_sessionmaker[AsyncSession],
                 sync_sessions: sessionmaker[Session] | None) -> None:
        self._sessions = sessions
        self._sync_sessions = sync_sessions

    async def run(self, work: Callable[Concatenate[Session, P], T], /,
                  *args: P.args, **kwargs: P.kwargs) -> T:
        """Run ``work(session, *args, **kwargs)`` and commit; return what it returned."""
        factory = self._sync_sessions
        if factory is None:
            return await self._in_async_session(
                lambda session: work(session, *args, **kwargs), autocommit=False)

        def in_thread() -> T:
            with factory() as session:
                value = work(session, *args, **kwargs)
                session.commit()
                return value

        # The thread finishes its transaction even if the caller is cancelled meanwhile:
        # a commit is never cut off halfway.
        return await asyncio.to_thread(in_thread)

    @property
    def dialect(self) -> str:
        """The database's SQLAlchemy dialect name: "sqlite" or "postgresql"."""
        bind = self._sessions.kw["bind"]
        return str(bind.dialect.name)

    async def run_one_statement(self, work: Callable[Concatenate[Session, P], T], /,
                                *args: P.args, **kwargs: P.kwargs) -> T:
        """Like ``run``, for ``work`` that issues at most one statement: on PostgreSQL in
        autocommit mode (no BEGIN, no COMMIT); elsewhere in a transaction, as ``run`` does.
        More than one statement here would not be atomic: that is the caller's promise."""
        if self._sync_sessions is not None or self.dialect != "postgresql":
            return await self.run(work, *args, **kwargs)
        return await self._in_async_session(
            lambda session: work(session, *args, **kwargs), autocommit=True)

    async def _in_async_session(self, work: Callable[[Session], T], *, autocommit: bool) -> T:
        async with self._sessions() as session:
            if autocommit:
                # Set before the session's first statement; the pool restores the
                # connection's isolation level when it is returned.
                await session.connection(execution_options={"isolation_level": "AUTOCOMMIT"})
            result = await session.run_sync(work)
            await session.commit()
            return result


_LOCKED_JOBS = "duplex.locked_jobs"
"""``session.info`` key: the transaction and the job ids it holds locked."""


def _held(session: Session) -> set[str] | None:
    """The current transaction's locked job ids (None on SQLite: no row locks there)."""
    if session.bind is None or session.bind.dialect.name == "sqlite":
        return None
    session.connection()  # begins the transaction if nothing has yet
    transaction = session.get_nested_transaction() or session.get_transaction()
    held: tuple[object, set[str]] | None = session.info.get(_LOCKED_JOBS)
    if held is None or held[0] is not transaction:
        held = (transaction, set())
        session.info[_LOCKED_JOBS] = held
    return held[1]


def lock_job(session: Session, job_id: str) -> None:
    """Hold the job's row locked (FOR UPDATE) to the end of the transaction, unless it already
    is; raise JobNotFoundError when there is no such job."""
    held = _held(session)
    if held is None or job_id in held:
        return
    locked = session.execute(select(Job.id).where(Job.id == job_id).with_for_update())
    if locked.first() is None:
        raise JobNotFoundError(job_id)
    held.add(job_id)


def note_updated(session: Session, job_id: str) -> None:
    """Record that the transaction has just updated the job's row, and so holds it locked."""
    held = _held(session)
    if held is not None:
        held.add(job_id)
