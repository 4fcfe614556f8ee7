"""A job's append-only history: attempts, problem revisions, LLM calls, diagnostics and
webhook deliveries. Rows are inserted, never updated.
"""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import func, select
from sqlalchemy.ext.asyncio import AsyncSession
from sqlalchemy.orm import selectinload

from app.db.models import Attempt, DiagnosticRow, ProblemRevision, WebhookDelivery, new_id
from app.db.repo import history_sync
from app.db.repo.bridge import on_async
from app.db.types import utcnow

# The writes live in ``history_sync``; these are their ``AsyncSession`` forms.
add_attempt = on_async(history_sync.add_attempt)
add_revision = on_async(history_sync.add_revision)
find_revision_by_text = on_async(history_sync.find_revision_by_text)
add_llm_call = on_async(history_sync.add_llm_call)
add_diagnostics = on_async(history_sync.add_diagnostics)
pddl_sha256 = history_sync.pddl_sha256


async def list_revisions(session: AsyncSession, *, job_id: str) -> Sequence[ProblemRevision]:
    statement = (
        select(ProblemRevision)
        .where(ProblemRevision.job_id == job_id)
        .order_by(ProblemRevision.seq)
    )
    return (await session.scalars(statement)).all()


async def list_attempts(session: AsyncSession, job_id: str) -> Sequence[Attempt]:
    """Return the job's attempts in order, each with its LLM calls, diagnostics and revision
    loaded (the relationships refuse lazy loading: async code cannot do it)."""
    statement = (
        select(Attempt)
        .where(Attempt.job_id == job_id)
        .order_by(Attempt.seq)
        .options(
            selectinload(Attempt.llm_calls),
            selectinload(Attempt.diagnostics),
            selectinload(Attempt.revision),
        )
    )
    return (await session.scalars(statement)).all()


async def count_attempts(session: AsyncSession, *, job_id: str) -> int:
    statement = select(func.count()).select_from(Attempt).where(Attempt.job_id == job_id)
    return int((await session.execute(statement)).scalar_one())


async def list_job_diagnostics(session: AsyncSession, *, job_id: str) -> Sequence[DiagnosticRow]:
    """Return every diagnostic of the job, attempts' and the job's own, oldest first."""
    statement = (
        select(DiagnosticRow)
        .where(DiagnosticRow.job_id == job_id)
        .order_by(DiagnosticRow.created_at, DiagnosticRow.seq)
    )
    return (await session.scalars(statement)).all()


async def add_webhook_delivery(
    session: AsyncSession,
    *,
    job_id: str,
    url: str,
    attempt_no: int,
    payload_sha256: str,
    status_code: int | None = None,
    error: str | None = None,
) -> WebhookDelivery:
    delivery = WebhookDelivery(
        id=new_id(),
        job_id=job_id,
        url=url,
        attempt_no=attempt_no,
        payload_sha256=payload_sha256,
        status_code=status_code,
        error=error,
        created_at=utcnow(),
    )
    session.add(delivery)
    await session.flush()
    return delivery


async def list_webhook_deliveries(
    session: AsyncSession, *, job_id: str
) -> Sequence[WebhookDelivery]:
    statement = (
        select(WebhookDelivery)
        .where(WebhookDelivery.job_id == job_id)
        .order_by(WebhookDelivery.created_at, WebhookDelivery.attempt_no)
    )
    return (await session.scalars(statement)).all()
