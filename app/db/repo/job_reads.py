"""Reading jobs: one job (a tenant's, or any for workers), a tenant's list in keyset pages, and
the jobs a sweeper must (re-)enqueue.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import ColumnElement, and_, or_, select
from sqlalchemy.orm import Session

from app.db.cursor import Cursor, decode_cursor, encode_cursor
from app.db.enums import JobStatus
from app.db.models import Job
from app.db.repo.function import repo_function
from app.db.types import utcnow

MAX_PAGE_SIZE = 200


def lease_expired(now: datetime) -> ColumnElement[bool]:
    # A running job without a lease has no worker that could ever finish it: claimable.
    return or_(Job.lease_expires_at.is_(None), Job.lease_expires_at < now)


def _reload(session: Session, *where: ColumnElement[bool]) -> Job | None:
    """Select one job, overwriting any stale copy in the session's identity map."""
    statement = select(Job).where(*where).execution_options(populate_existing=True)
    return session.scalars(statement).one_or_none()


@repo_function
def get_job(session: Session, *, job_id: str, tenant: str) -> Job | None:
    """Return the tenant's job, or None (also for another tenant's job: the API answers 404)."""
    return _reload(session, Job.id == job_id, Job.tenant == tenant)


@repo_function
def load_job(session: Session, *, job_id: str) -> Job | None:
    """Return a job whatever its tenant: for workers and the sweeper, never for the API."""
    return _reload(session, Job.id == job_id)


@repo_function
def find_job_by_idempotency_key(
    session: Session, *, tenant: str, idempotency_key: str
) -> Job | None:
    return _reload(session, Job.tenant == tenant, Job.idempotency_key == idempotency_key)


@dataclass(frozen=True)
class JobPage:
    jobs: Sequence[Job]
    next_cursor: str | None
    """Pass to ``list_jobs`` for the next page; None on the last page."""


@repo_function
def list_jobs(
    session: Session,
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
    rows = list(session.scalars(statement).all())
    if len(rows) <= limit:
        return JobPage(jobs=rows, next_cursor=None)
    last = rows[limit - 1]
    return JobPage(jobs=rows[:limit], next_cursor=encode_cursor(Cursor(last.created_at, last.id)))


@repo_function
def stale_jobs(
    session: Session,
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
    return session.scalars(statement).all()
