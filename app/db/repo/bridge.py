"""Synchronous repository functions, offered to ``AsyncSession`` callers.

A function written once against a ``Session`` serves both worlds: async code awaits it through
``AsyncSession.run_sync`` (SQLAlchemy runs it on the async driver), and the fast path calls it
directly in a worker thread with a synchronous engine (``app.db.transactions``).
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Concatenate, ParamSpec, TypeVar

from sqlalchemy.ext.asyncio import AsyncSession
from sqlalchemy.orm import Session

P = ParamSpec("P")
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
