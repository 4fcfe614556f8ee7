"""Synchronous repository functions, offered to ``AsyncSession`` callers.

A function written once against a ``Session`` serves both worlds: async code awaits it through
``AsyncSession.run_sync`` (SQLAlchemy runs it on the async driver), and the fast path calls it
directly in a worker thread with a synchronous engine (``app.db.transactions``).
``with_session`` makes a repository function out of a function that builds rows (or a
statement) and one that sends them, so the builder serves a combined statement as well.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Concatenate, ParamSpec, TypeVar

from sqlalchemy.ext.asyncio import AsyncSession
from sqlalchemy.orm import Session

P = ParamSpec("P")
R = TypeVar("R")
T = TypeVar("T")


def on_async(
    work: Callable[Concatenate[Session, P], T],
) -> Callable[Concatenate[AsyncSession, P], Awaitable[T]]:
    """Return ``work`` as a coroutine function taking an ``AsyncSession``."""

    async def run(session: AsyncSession, /, *args: P.args, **kwargs: P.kwargs) -> T:
        return await session.run_sync(work, *args, **kwargs)

    run.__name__ = work.__name__
    run.__qualname__ = work.__qualname__
    run.__doc__ = work.__doc__
    return run


def with_session(
    values: Callable[P, R], store: Callable[[Session, R], T], doc: str,
) -> Callable[Concatenate[Session, P], T]:
    """``values``' signature with a session first: build the row(s), then ``store`` them."""

    def run(session: Session, /, *args: P.args, **kwargs: P.kwargs) -> T:
        return store(session, values(*args, **kwargs))

    run.__doc__ = doc
    return run
