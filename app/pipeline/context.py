"""What the request use cases (``submit_plan``, ``report_progress``) work with, and nothing more.

``app.resources.open_resources`` builds it from the process's parts, beside the rest; the
pipeline never sees the whole resources object (the composition root stands above it).
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from dataclasses import dataclass

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.config import Settings
from app.db.unit_of_work import Transactions
from app.metrics import Metrics
from app.pipeline.fast import FastContext
from app.pipeline.improve import Improver
from app.pipeline.slow import SlowContext
from app.planning import DomainLibrary
from app.queue import JobQueue

Spawn = Callable[[Awaitable[None] | None], None]
"""Runs work in the background (a webhook delivery), awaited at shutdown; None is no work."""


@dataclass(frozen=True)
class UseCaseContext:
    settings: Settings
    """The request limits (sizes, waits, planner limits) the use cases apply."""
    library: DomainLibrary
    sessions: async_sessionmaker[AsyncSession]
    transactions: Transactions
    """Whole transactions of synchronous work (the fast path's writes): see its module."""
    metrics: Metrics
    queue: JobQueue
    """Where a failed fast attempt's job goes for the slow system."""
    fast: FastContext
    slow: SlowContext
    """Whether a repair can run (its model, its rounds) and the webhook notifier."""
    spawn: Spawn
    fast_owner: str
    """The lease owner the fast path holds its jobs under. Not the process's instance id, which
    its in-process worker claims jobs with: a fast request that outlived its lease must not
    finish a job that the worker has taken over meanwhile."""
    improver: Improver | None = None
    """Succeeded jobs' background plan improvement (None: a process that runs none)."""
