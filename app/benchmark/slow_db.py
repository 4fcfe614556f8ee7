"""The bench-private database the ``full`` system runs its slow jobs in.

The slow system is database-driven (it loads a job's history, stores every round, holds a
lease), so ``full`` gives it a real one: a SQLite file migrated to head once per bench run,
kept in ``--out DIR`` (every job can be replayed there afterwards) or in a temporary folder
that is removed when the run ends. It is never the service's database.
"""

from __future__ import annotations

import os
import tempfile
import uuid
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db.migrate import upgrade_to_head
from app.db.session import make_engine, make_sessionmaker
from app.planning import DomainLibrary

SLOW_DB_NAME = "full-jobs.sqlite"
BENCH_TENANT = "bench"
"""The tenant of every bench job: the file holds nothing else, the name only keeps rows legible."""


@dataclass(frozen=True)
class SlowStore:
    """Where ``full`` keeps its jobs, and what the slow system needs to find their domains."""

    sessions: async_sessionmaker[AsyncSession]
    library: DomainLibrary
    path: Path
    owner: str
    """The lease owner of this bench process (one worker: nobody else claims its jobs)."""
    lease_s: float
    """The job lease the slow system renews while a round runs (DUPLEX_JOB_LEASE_S)."""


def database_url(path: Path) -> str:
    return f"sqlite+aiosqlite:///{path}"


@asynccontextmanager
async def open_slow_store(out: Path | None, library: DomainLibrary, *, lease_s: float,
                          migrations: Path | None = None) -> AsyncIterator[SlowStore]:
    """Create (or reuse, on a resumed ``--out``) the migrated database; dispose of it after."""
    with tempfile.TemporaryDirectory(prefix="duplex-bench-") as scratch:
        folder = out if out is not None else Path(scratch)
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / SLOW_DB_NAME
        url = database_url(path.resolve())
        await upgrade_to_head(url, migrations=migrations)
        engine = make_engine(url)
        try:
            yield SlowStore(sessions=make_sessionmaker(engine), library=library, path=path,
                            owner=f"bench-{os.getpid()}-{uuid.uuid4().hex[:6]}",
                            lease_s=lease_s)
        finally:
            await engine.dispose()
