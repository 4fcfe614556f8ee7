"""Repository functions: every read and write the service and the workers make.

Each takes an ``AsyncSession`` and keyword arguments, does one thing, and leaves committing to
the caller (one transaction per request or per worker step). Rules they keep:

- Tenant scoping: the API's reads take ``tenant`` and never see another tenant's rows.
- Job state changes are single conditional UPDATE statements (claim, renew, finish, cancel):
  atomic on SQLite and PostgreSQL alike, no read-then-write race. Each bumps ``jobs.version``
  (the ETag) and ``updated_at``; a lease renewal, invisible to clients, bumps neither.
  These statements do not refresh Job objects already loaded: read the job again (``get_job``
  re-reads from the database) to see the new state.
- History (attempts, revisions, LLM calls, diagnostics, deliveries) is only ever inserted.
- Time comes from ``now`` where given (tests move the clock), else the UTC wall clock.
"""

from __future__ import annotations

import hashlib
import secrets
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta
from typing import Any

from sqlalchemy import ColumnElement, and_, func, insert, or_, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import AsyncSession
from sqlalchemy.orm import selectinload

from app.db.cursor import Cursor, decode_cursor, encode_cursor
from app.db.enums import FINAL_STATUSES, AttemptOutcome, FailureReason, JobStatus, System
from app.db.errors import DomainExistsError, IdempotencyKeyTakenError, JobNotFoundError
from app.db.models import (
    ApiKey,
    Attempt,
    DiagnosticRow,
    Domain,
    Job,
    LlmCall,
    ProblemRevision,
    WebhookDelivery,
    new_id,
)
from app.db.types import utcnow
from app.planning.diagnostics import Diagnostic

MAX_PAGE_SIZE = 200
API_KEY_PREFIX = "dpx_"
"""Marks our secrets (secret scanners can match it); the random part follows."""
API_KEY_RANDOM_BYTES = 32


def _bump(now: datetime) -> dict[str, Any]:
    """The columns every job state change sets."""
    return {"version": Job.version + 1, "updated_at": now}


def _lease_expired(now: datetime) -> ColumnElement[bool]:
    # A running job without a lease has no worker that could ever finish it: claimable.
    return or_(Job.lease_expires_at.is_(None), Job.lease_expires_at < now)


async def _update_job(
    session: AsyncSession, job_id: str, *where: ColumnElement[bool], values: dict[str, Any]
) -> bool:
    """Run one conditional UPDATE of a job; return whether it matched."""
    statement = (
        update(Job)
        .where(Job.id == job_id, *where)
        .values(**values)
        .returning(Job.id)
        .execution_options(synchronize_session=False)
    )
    return (await session.execute(statement)).first() is not None


async def _reload(session: AsyncSession, *where: ColumnElement[bool]) -> Job | None:
    """Select one job, overwriting any stale copy in the session's identity map."""
    statement = select(Job).where(*where).execution_options(populate_existing=True)
    return (await session.scalars(statement)).one_or_none()


# ---- jobs ---------------------------------------------------------------------------------


async def create_job(
    session: AsyncSession,
    *,
    tenant: str,
    domain_id: str,
    task: str,
    observation: Any | None = None,
    options: dict[str, Any] | None = None,
    idempotency_key: str | None = None,
    webhook_url: str | None = None,
    webhook_secret: str | None = None,
    status: JobStatus = JobStatus.QUEUED,
    now: datetime | None = None,
) -> Job:
    """Insert a job and flush it. Raise IdempotencyKeyTakenError (after rolling the session
    back) when the tenant already has a job with ``idempotency_key``."""
    now = now or utcnow()
    job = Job(
        id=new_id(),
        tenant=tenant,
        domain_id=domain_id,
        task=task,
        observation=observation,
        options=options or {},
        status=status,
        idempotency_key=idempotency_key,
        webhook_url=webhook_url,
        webhook_secret=webhook_secret,
        version=1,
        rounds_used=0,
        cancel_requested=False,
        created_at=now,
        updated_at=now,
    )
    session.add(job)
    try:
        await session.flush()
    except IntegrityError as exc:
        await session.rollback()
        if idempotency_key is None:
            raise
        raise IdempotencyKeyTakenError(tenant, idempotency_key) from exc
    return job


async def get_job(session: AsyncSession, *, job_id: str, tenant: str) -> Job | None:
    """Return the tenant's job, or None (also for another tenant's job: the API answers 404)."""
    return await _reload(session, Job.id == job_id, Job.tenant == tenant)


async def load_job(session: AsyncSession, *, job_id: str) -> Job | None:
    """Return a job whatever its tenant: for workers and the sweeper, never for the API."""
    return await _reload(session, Job.id == job_id)


async def find_job_by_idempotency_key(
    session: AsyncSession, *, tenant: str, idempotency_key: str
) -> Job | None:
    return await _reload(session, Job.tenant == tenant, Job.idempotency_key == idempotency_key)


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


async def claim_job(
    session: AsyncSession, *, job_id: str, owner: str, lease_s: float, now: datetime | None = None
) -> bool:
    """Take the job for ``owner`` for ``lease_s`` seconds and mark it running. Only a queued job,
    or a running one whose lease expired (its worker died), can be claimed; of two claimers at
    the same time exactly one gets True."""
    now = now or utcnow()
    return await _update_job(
        session,
        job_id,
        or_(
            Job.status == JobStatus.QUEUED,
            and_(Job.status == JobStatus.RUNNING, _lease_expired(now)),
        ),
        values={
            "status": JobStatus.RUNNING,
            "lease_owner": owner,
            "lease_expires_at": now + timedelta(seconds=lease_s),
            "started_at": func.coalesce(Job.started_at, now),
            **_bump(now),
        },
    )


async def renew_lease(
    session: AsyncSession, *, job_id: str, owner: str, lease_s: float, now: datetime | None = None
) -> bool:
    """Extend ``owner``'s lease; False when the job is no longer running under that owner (the
    lease expired and another worker took it: stop working on it). No version bump: clients
    see no change."""
    now = now or utcnow()
    return await _update_job(
        session,
        job_id,
        Job.status == JobStatus.RUNNING,
        Job.lease_owner == owner,
        values={"lease_expires_at": now + timedelta(seconds=lease_s)},
    )


async def release_job(
    session: AsyncSession, *, job_id: str, owner: str, now: datetime | None = None
) -> bool:
    """Give a running job back to the queue (graceful shutdown mid-job): queued, no lease."""
    now = now or utcnow()
    return await _update_job(
        session,
        job_id,
        Job.status == JobStatus.RUNNING,
        Job.lease_owner == owner,
        values={
            "status": JobStatus.QUEUED,
            "lease_owner": None,
            "lease_expires_at": None,
            **_bump(now),
        },
    )


async def record_progress(
    session: AsyncSession,
    *,
    job_id: str,
    owner: str | None,
    rounds_used: int,
    system: System | None = None,
    now: datetime | None = None,
) -> bool:
    """Record how many repair rounds a job used so far (and which system is at work)."""
    now = now or utcnow()
    where: list[ColumnElement[bool]] = [Job.status.not_in(FINAL_STATUSES)]
    if owner is not None:
        where.append(Job.lease_owner == owner)
    values: dict[str, Any] = {"rounds_used": rounds_used, **_bump(now)}
    if system is not None:
        values["system"] = system
    return await _update_job(session, job_id, *where, values=values)


async def finish_job(
    session: AsyncSession,
    *,
    job_id: str,
    status: JobStatus,
    owner: str | None = None,
    system: System | None = None,
    failure_reason: FailureReason | str | None = None,
    failure_message: str | None = None,
    plan: list[str] | None = None,
    plan_words: list[str] | None = None,
    plan_cost: float | None = None,
    planner_config: str | None = None,
    rounds_used: int | None = None,
    now: datetime | None = None,
) -> bool:
    """Put a job in its final state with its result, and drop its lease. False when the job is
    already final, or (``owner`` given) no longer held by ``owner``: a final state is never
    overwritten."""
    if status not in FINAL_STATUSES:
        raise ValueError(f"{status!r} is not a final status")
    now = now or utcnow()
    where: list[ColumnElement[bool]] = [Job.status.not_in(FINAL_STATUSES)]
    if owner is not None:
        where.append(Job.lease_owner == owner)
    values: dict[str, Any] = {
        "status": status,
        "failure_reason": None if failure_reason is None else str(failure_reason),
        "failure_message": failure_message,
        "plan": plan,
        "plan_words": plan_words,
        "plan_cost": plan_cost,
        "planner_config": planner_config,
        "lease_owner": None,
        "lease_expires_at": None,
        "finished_at": now,
        "started_at": func.coalesce(Job.started_at, now),
        **_bump(now),
    }
    if system is not None:
        values["system"] = system
    if rounds_used is not None:
        values["rounds_used"] = rounds_used
    return await _update_job(session, job_id, *where, values=values)


async def request_cancel(
    session: AsyncSession, *, job_id: str, tenant: str, now: datetime | None = None
) -> Job | None:
    """Cancel the tenant's job and return it (None if not found): a queued job becomes
    cancelled at once and never starts; a running one gets ``cancel_requested`` and its worker
    stops after the current step; a final job is left as it is."""
    now = now or utcnow()
    tenant_match = Job.tenant == tenant
    cancelled = await _update_job(
        session,
        job_id,
        tenant_match,
        Job.status == JobStatus.QUEUED,
        values={
            "status": JobStatus.CANCELLED,
            "cancel_requested": True,
            "failure_reason": str(FailureReason.CANCELLED),
            "failure_message": "cancelled before it started",
            "finished_at": now,
            **_bump(now),
        },
    )
    if not cancelled:
        await _update_job(
            session,
            job_id,
            tenant_match,
            Job.status == JobStatus.RUNNING,
            Job.cancel_requested.is_(False),
            values={"cancel_requested": True, **_bump(now)},
        )
    return await get_job(session, job_id=job_id, tenant=tenant)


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
                and_(Job.status == JobStatus.RUNNING, _lease_expired(now)),
            )
        )
        .order_by(Job.created_at, Job.id)
        .limit(limit)
    )
    return (await session.scalars(statement)).all()


# ---- history: attempts, revisions, LLM calls, diagnostics, webhook deliveries ---------------


async def _insert_with_next_seq(
    session: AsyncSession, model: type[Attempt] | type[ProblemRevision], values: dict[str, Any]
) -> str:
    """Insert a row whose ``seq`` is 1 + the job's highest so far; return its id.

    The seq is computed inside the INSERT itself (one statement: atomic under SQLite's single
    writer). On PostgreSQL two transactions could still compute the same max, so the job row
    is locked first (FOR UPDATE, which SQLite does without); the UNIQUE(job_id, seq) constraint
    is the last guard either way.
    """
    job_id = values["job_id"]
    locked = await session.execute(select(Job.id).where(Job.id == job_id).with_for_update())
    if locked.first() is None:
        raise JobNotFoundError(job_id)
    row_id = new_id()
    next_seq = (
        select(func.coalesce(func.max(model.seq), 0) + 1)
        .where(model.job_id == job_id)
        .scalar_subquery()
    )
    await session.execute(insert(model).values(id=row_id, seq=next_seq, **values))
    return row_id


async def add_attempt(
    session: AsyncSession,
    *,
    job_id: str,
    system: System,
    round: int,
    kind: str,
    outcome: AttemptOutcome,
    extractor: str | None = None,
    model: str | None = None,
    extraction: Any | None = None,
    checked_extraction: Any | None = None,
    planner_outcome: str | None = None,
    planner_output: dict[str, Any] | None = None,
    plan: list[str] | None = None,
    validation: dict[str, Any] | None = None,
    failure_reason: FailureReason | str | None = None,
    revision_id: str | None = None,
    started_at: datetime | None = None,
    finished_at: datetime | None = None,
    timings: dict[str, Any] | None = None,
) -> Attempt:
    """Append a finished attempt to the job's history, numbered next (seq 1, 2, ...)."""
    now = utcnow()
    attempt_id = await _insert_with_next_seq(
        session,
        Attempt,
        {
            "job_id": job_id,
            "system": system,
            "round": round,
            "kind": kind,
            "outcome": outcome,
            "extractor": extractor,
            "model": model,
            "extraction": extraction,
            "checked_extraction": checked_extraction,
            "planner_outcome": planner_outcome,
            "planner_output": planner_output,
            "plan": plan,
            "validation": validation,
            "failure_reason": None if failure_reason is None else str(failure_reason),
            "revision_id": revision_id,
            "started_at": started_at or now,
            "finished_at": finished_at or now,
            "timings": timings,
        },
    )
    attempt = await session.get(Attempt, attempt_id)
    assert attempt is not None  # just inserted in this transaction
    return attempt


def pddl_sha256(pddl: str) -> str:
    return hashlib.sha256(pddl.encode("utf-8")).hexdigest()


async def add_revision(
    session: AsyncSession,
    *,
    job_id: str,
    source: str,
    pddl: str,
    round: int = 0,
    parent_id: str | None = None,
    now: datetime | None = None,
) -> ProblemRevision:
    """Append a problem PDDL revision (seq 1, 2, ... within the job), with its parent."""
    revision_id = await _insert_with_next_seq(
        session,
        ProblemRevision,
        {
            "job_id": job_id,
            "parent_id": parent_id,
            "source": source,
            "round": round,
            "pddl": pddl,
            "sha256": pddl_sha256(pddl),
            "created_at": now or utcnow(),
        },
    )
    revision = await session.get(ProblemRevision, revision_id)
    assert revision is not None  # just inserted in this transaction
    return revision


async def find_revision_by_text(
    session: AsyncSession, *, job_id: str, pddl: str
) -> ProblemRevision | None:
    """Return the job's earliest revision with exactly this text (a repeat means no progress)."""
    statement = (
        select(ProblemRevision)
        .where(ProblemRevision.job_id == job_id, ProblemRevision.sha256 == pddl_sha256(pddl))
        .order_by(ProblemRevision.seq)
        .limit(1)
    )
    return (await session.scalars(statement)).first()


async def list_revisions(session: AsyncSession, *, job_id: str) -> Sequence[ProblemRevision]:
    statement = (
        select(ProblemRevision)
        .where(ProblemRevision.job_id == job_id)
        .order_by(ProblemRevision.seq)
    )
    return (await session.scalars(statement)).all()


async def add_llm_call(
    session: AsyncSession,
    *,
    job_id: str,
    purpose: str,
    model: str,
    base_url: str,
    messages: Any,
    attempt_id: str | None = None,
    response_format: str | None = None,
    raw_response: str | None = None,
    parsed: Any | None = None,
    parse_error: str | None = None,
    prompt_tokens: int | None = None,
    completion_tokens: int | None = None,
    latency_s: float | None = None,
    retries: int = 0,
    status_code: int | None = None,
    error: str | None = None,
    created_at: datetime | None = None,
) -> LlmCall:
    call = LlmCall(
        id=new_id(),
        job_id=job_id,
        attempt_id=attempt_id,
        purpose=purpose,
        model=model,
        base_url=base_url,
        messages=messages,
        response_format=response_format,
        raw_response=raw_response,
        parsed=parsed,
        parse_error=parse_error,
        prompt_tokens=prompt_tokens,
        completion_tokens=completion_tokens,
        latency_s=latency_s,
        retries=retries,
        status_code=status_code,
        error=error,
        created_at=created_at or utcnow(),
    )
    session.add(call)
    await session.flush()
    return call


async def add_diagnostics(
    session: AsyncSession,
    *,
    job_id: str,
    diagnostics: Iterable[Diagnostic],
    attempt_id: str | None = None,
    now: datetime | None = None,
) -> list[DiagnosticRow]:
    """Store diagnostics in the order given (``seq`` keeps it: they share ``created_at``)."""
    now = now or utcnow()
    rows = [
        DiagnosticRow(
            id=new_id(),
            job_id=job_id,
            attempt_id=attempt_id,
            seq=index,
            level=diagnostic.level,
            code=diagnostic.code,
            severity=str(diagnostic.severity),
            message=diagnostic.message,
            subject=list(diagnostic.subject),
            created_at=now,
        )
        for index, diagnostic in enumerate(diagnostics)
    ]
    session.add_all(rows)
    await session.flush()
    return rows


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


# ---- API keys -------------------------------------------------------------------------------


def hash_secret(secret: str) -> str:
    return hashlib.sha256(secret.encode("utf-8")).hexdigest()


async def create_api_key(
    session: AsyncSession, *, tenant: str, name: str, is_admin: bool = False
) -> tuple[ApiKey, str]:
    """Create a key; return it and its secret. The secret is shown this once: only its hash
    is stored."""
    secret = API_KEY_PREFIX + secrets.token_urlsafe(API_KEY_RANDOM_BYTES)
    key = ApiKey(
        id=new_id(),
        tenant=tenant,
        name=name,
        key_hash=hash_secret(secret),
        prefix=secret[:8],
        is_admin=is_admin,
        created_at=utcnow(),
    )
    session.add(key)
    await session.flush()
    return key, secret


async def find_api_key(session: AsyncSession, secret: str) -> ApiKey | None:
    """Return the unrevoked key whose secret this is, or None."""
    statement = select(ApiKey).where(
        ApiKey.key_hash == hash_secret(secret), ApiKey.revoked_at.is_(None)
    )
    return (await session.scalars(statement)).first()


async def revoke_api_key(
    session: AsyncSession, *, key_id: str, now: datetime | None = None
) -> bool:
    statement = (
        update(ApiKey)
        .where(ApiKey.id == key_id, ApiKey.revoked_at.is_(None))
        .values(revoked_at=now or utcnow())
        .returning(ApiKey.id)
        .execution_options(synchronize_session=False)
    )
    return (await session.execute(statement)).first() is not None


async def list_api_keys(session: AsyncSession, *, tenant: str | None = None) -> Sequence[ApiKey]:
    """Return the keys (of one tenant, or all), revoked ones included, oldest first."""
    statement = select(ApiKey).order_by(ApiKey.created_at, ApiKey.id)
    if tenant is not None:
        statement = statement.where(ApiKey.tenant == tenant)
    return (await session.scalars(statement)).all()


async def has_active_api_keys(session: AsyncSession) -> bool:
    """Whether any unrevoked key exists (without one, the server binds only to loopback)."""
    statement = select(ApiKey.id).where(ApiKey.revoked_at.is_(None)).limit(1)
    return (await session.execute(statement)).first() is not None


# ---- registered domains ---------------------------------------------------------------------


def _visible_to(tenant: str) -> ColumnElement[bool]:
    return or_(Domain.tenant == tenant, Domain.tenant.is_(None))


async def add_domain(
    session: AsyncSession,
    *,
    domain_id: str,
    title: str,
    pddl: str,
    yaml: str,
    tenant: str | None = None,
    created_by: str | None = None,
) -> Domain:
    """Register a domain (``tenant`` None: visible to all). Raise DomainExistsError (after
    rolling the session back) if the id is taken."""
    domain = Domain(
        id=domain_id,
        tenant=tenant,
        title=title,
        pddl=pddl,
        yaml=yaml,
        created_by=created_by,
        created_at=utcnow(),
    )
    session.add(domain)
    try:
        await session.flush()
    except IntegrityError as exc:
        await session.rollback()
        raise DomainExistsError(domain_id) from exc
    return domain


async def get_domain(session: AsyncSession, *, domain_id: str, tenant: str) -> Domain | None:
    """Return the registered domain if the tenant may see it (its own, or a shared one)."""
    statement = select(Domain).where(Domain.id == domain_id, _visible_to(tenant))
    return (await session.scalars(statement)).first()


async def list_domains(session: AsyncSession, *, tenant: str) -> Sequence[Domain]:
    statement = select(Domain).where(_visible_to(tenant)).order_by(Domain.id)
    return (await session.scalars(statement)).all()


async def delete_domain(session: AsyncSession, *, domain_id: str, tenant: str) -> bool:
    """Delete the registered domain the tenant sees under this id; False if there is none."""
    domain = await get_domain(session, domain_id=domain_id, tenant=tenant)
    if domain is None:
        return False
    await session.delete(domain)
    await session.flush()
    return True
