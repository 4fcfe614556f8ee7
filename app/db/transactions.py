"""Run a synchronous unit of database work as one transaction, from async code.

With aiosqlite every statement is several hand-offs between the event loop and the driver's
thread (open a cursor, execute, fetch, close), each a thread wake-up. On an SQLite file the
work instead runs whole in a worker thread on the standard library's driver: one hand-off for
the transaction. That is what makes the fast path's final write cheap (bench/RESULTS.md).
Elsewhere (PostgreSQL, in-memory SQLite) it runs in an async session through ``run_sync``.
Either way it commits at the end and rolls back on an exception.

A unit that is one statement needs no transaction around it on PostgreSQL: the statement is
atomic by itself. ``run_one_statement`` sends it in autocommit mode, which spares the BEGIN and
COMMIT round trips (the fast path's final write is such a statement).
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Concatenate, ParamSpec, TypeVar

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker
from sqlalchemy.orm import Session, sessionmaker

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
