"""Jobs: create, read, list (keyset pages), and the state changes (claim, lease, finish,
cancel) as single conditional UPDATE statements.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import and_, or_, select, update
from sqlalchemy.ext.asyncio import AsyncSession

from app.db.cursor import Cursor, decode_cursor, encode_cursor
from app.db.enums import JobStatus
from app.db.models import Job
from app.db.repo import jobs_sync
from app.db.repo.bridge import on_async
from app.db.repo.jobs_sync import lease_expired
from app.db.types import utcnow

MAX_PAGE_SIZE = 200

# The single-job reads and the state changes live in ``jobs_sync``; these are their
# ``AsyncSession`` forms.
create_job = on_async(jobs_sync.create_job)
get_job = on_async(jobs_sync.get_job)
load_job = on_async(jobs_sync.load_job)
find_job_by_idempotency_key = on_async(jobs_sync.find_job_by_idempotency_key)
claim_job = on_async(jobs_sync.claim_job)
renew_lease = on_async(jobs_sync.renew_lease)
release_job = on_async(jobs_sync.release_job)
end_crashed_claim = on_async(jobs_sync.end_crashed_claim)
fail_crashed_job = on_async(jobs_sync.fail_crashed_job)
record_progress = on_async(jobs_sync.record_progress)
finish_job = on_async(jobs_sync.finish_job)
request_cancel = on_async(jobs_sync.request_cancel)


@dataclass(frozen=True)
class JobPage:
    jobs: Sequence[Job]
    next_cursor: str | None
    """Pass to ``list_jobs`` for the next page; None on the last page."""


async def list_jobs(
    session: AsyncSession,
    *,
    tenant: str,
    status: JobStatus | None = None,
    domain_id: str | None = None,
    limit: int = 50,
    cursor: str | None = None,
) -> JobPage:
    """Return the tenant's jobs, newest first, ``limit`` (at most MAX_PAGE_SIZE) a page.

    Keyset pagination on (created_at, id): a page never repeats or skips a job because others
    were created meanwhile. Raise InvalidCursorError for a cursor this function did not make.
    """
    if limit < 1:
        raise ValueError(f"limit must be at least 1, not {limit}")
    limit = min(limit, MAX_PAGE_SIZE)
    statement = select(Job).where(Job.tenant == tenant)
    if status is not None:
        statement = statement.where(Job.status == status)
    if domain_id is not None:
        statement = statement.where(Job.domain_id == domain_id)
    if cursor is not None:
        after = decode_cursor(cursor)
        statement = statement.where(
            or_(
                Job.created_at < after.created_at,
                and_(Job.created_at == after.created_at, Job.id < after.id),
            )
        )
    statement = statement.order_by(Job.created_at.desc(), Job.id.desc()).limit(limit + 1)
    rows = list((await session.scalars(statement)).all())
    if len(rows) <= limit:
        return JobPage(jobs=rows, next_cursor=None)
    last = rows[limit - 1]
    return JobPage(jobs=rows[:limit], next_cursor=encode_cursor(Cursor(last.created_at, last.id)))


async def stale_jobs(
    session: AsyncSession,
    *,
    now: datetime | None = None,
    queued_grace_s: float = 0.0,
    limit: int = 100,
) -> Sequence[Job]:
    """Return the jobs a sweeper must (re-)enqueue, oldest first: queued ones not touched for
    ``queued_grace_s`` (a fresh one is probably being enqueued right now), and running ones
    whose lease expired."""
    now = now or utcnow()
    statement = (
        select(Job)
        .where(
            or_(
                and_(
                    Job.status == JobStatus.QUEUED,
                    Job.updated_at <= now - timedelta(seconds=queued_grace_s),
                ),
                and_(Job.status == JobStatus.RUNNING, lease_expired(now)),
            )
        )
        .order_by(Job.created_at, Job.id)
        .limit(limit)
    )
    return (await session.scalars(statement)).all()


async def release_running_jobs(session: AsyncSession) -> int:
    """Put every running job back in the queue, unleased; return how many there were. Only for
    a process that is the only worker, at its start: their claims were a previous run's."""
    result = await session.execute(
        update(Job)
        .where(Job.status == JobStatus.RUNNING)
        .values(status=JobStatus.QUEUED, lease_owner=None, lease_expires_at=None,
                version=Job.version + 1, updated_at=utcnow())
        .returning(Job.id)
    )
    return len(result.scalars().all())
