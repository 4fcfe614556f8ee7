"""The one place where a repository function gets its two faces.

Every repository function is written once, synchronously, against a ``Session``. Decorated
with ``repo_function`` it is awaited by async code with an ``AsyncSession``
(``await repo.get_job(session, ...)``: SQLAlchemy's ``run_sync`` runs it on the async driver),
and its ``sync`` form runs in a whole synchronous transaction (``app.db.unit_of_work``), as the
fast path's writes do. ``row_writer`` makes one out of a row builder and the insert that sends
the row(s), so the builder also serves the one-statement finish (``finish_with_history``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Concatenate, Generic, ParamSpec, TypeVar

from sqlalchemy.ext.asyncio import AsyncSession
from sqlalchemy.orm import Session

P = ParamSpec("P")
R = TypeVar("R")
T = TypeVar("T")


class RepoFunction(Generic[P, T]):
    """``sync(session, ...)`` on a ``Session``; calling it with an ``AsyncSession`` awaits the
    same work there."""

    def __init__(self, sync: Callable[Concatenate[Session, P], T]) -> None:
        self.sync = sync
        functools.update_wrapper(self, sync)

    async def __call__(self, session: AsyncSession, /, *args: P.args, **kwargs: P.kwargs) -> T:
        return await session.run_sync(self.sync, *args, **kwargs)


def repo_function(sync: Callable[Concatenate[Session, P], T]) -> RepoFunction[P, T]:
    """Decorator: the repository function written as ``sync``."""
    return RepoFunction(sync)


def row_writer(build: Callable[P, R], insert: Callable[[Session, R], T], *,
               doc: str) -> RepoFunction[P, T]:
    """The repository function that builds row(s) with ``build`` (its keyword arguments are
    the function's) and sends them with ``insert``."""

    def write(session: Session, /, *args: P.args, **kwargs: P.kwargs) -> T:
        return insert(session, build(*args, **kwargs))

    write.__doc__ = doc
    return RepoFunction(write)
