"""Jobs: the INSERT of a new one, and its state changes (claim, lease, progress, cancel) as
single conditional UPDATE statements. The final UPDATE is ``job_finish``'s; reads are
``job_reads``'.
"""

from __future__ import annotations

from datetime import datetime, timedelta
from typing import Any

from sqlalchemy import ColumnElement, and_, case, func, or_, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import InstrumentedAttribute, Session

from app.db.enums import FINAL_STATUSES, FailureReason, JobStatus, System
from app.db.errors import IdempotencyKeyTakenError
from app.db.models import Job, new_id
from app.db.repo.function import repo_function
from app.db.repo.job_reads import get_job, lease_expired
from app.db.types import utcnow
from app.db.unit_of_work import note_updated


def _bump(now: datetime) -> dict[str, Any]:
    """The columns every job state change sets."""
    return {"version": Job.version + 1, "updated_at": now}


def _claimable(now: datetime) -> ColumnElement[bool]:
    """Queued, or running with its lease run out (its worker died): what a claim may take."""
    return or_(Job.status == JobStatus.QUEUED,
               and_(Job.status == JobStatus.RUNNING, lease_expired(now)))


def _update_job(
    session: Session, job_id: str, *where: ColumnElement[bool], values: dict[str, Any]
) -> bool:
    """Run one conditional UPDATE of a job; return whether it matched."""
    statement = (
        update(Job)
        .where(Job.id == job_id, *where)
        .values(**values)
        .returning(Job.id)
        .execution_options(synchronize_session=False)
    )
    if session.execute(statement).first() is None:
        return False
    note_updated(session, job_id)
    return True


@repo_function
def create_job(
    session: Session,
    *,
    tenant: str,
    domain_id: str,
    task: str,
    domain_version: int | None = None,
    domain_version_id: str | None = None,
    observation: Any | None = None,
    options: dict[str, Any] | None = None,
    idempotency_key: str | None = None,
    webhook_url: str | None = None,
    webhook_secret: str | None = None,
    status: JobStatus = JobStatus.QUEUED,
    lease_owner: str | None = None,
    lease_s: float | None = None,
    job_id: str | None = None,
    now: datetime | None = None,
) -> Job:
    """Insert a job (with ``job_id``, or a new id) and flush it. With ``lease_owner`` and
    ``lease_s`` it is created running and already held, as if just claimed. Raise
    IdempotencyKeyTakenError (after rolling the session back) when the tenant already has a
    job with ``idempotency_key``."""
    now = now or utcnow()
    held = lease_owner is not None and lease_s is not None
    job = Job(
        id=job_id or new_id(),
        tenant=tenant,
        domain_id=domain_id,
        domain_version=domain_version,
        domain_version_id=domain_version_id,
        task=task,
        observation=observation,
        options=options or {},
        status=JobStatus.RUNNING if held else status,
        lease_owner=lease_owner if held else None,
        lease_expires_at=now + timedelta(seconds=lease_s) if held and lease_s else None,
        started_at=now if held else None,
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
        session.flush()
    except IntegrityError as exc:
        session.rollback()
        if idempotency_key is None:
            raise
        raise IdempotencyKeyTakenError(tenant, idempotency_key) from exc
    return job


@repo_function
def claim_job(
    session: Session, *, job_id: str, owner: str, lease_s: float, now: datetime | None = None
) -> bool:
    """Take the job for ``owner`` for ``lease_s`` seconds and mark it running. Only a queued job,
    or a running one whose lease expired (its worker died), can be claimed; of two claimers at
    the same time exactly one gets True. The claim counts as a crash (``Job.crashes``) until
    it ends in order: the job final, or handed back with ``release_job``."""
    now = now or utcnow()
    return _update_job(
        session,
        job_id,
        _claimable(now),
        values={
            "status": JobStatus.RUNNING,
            "lease_owner": owner,
            "lease_expires_at": now + timedelta(seconds=lease_s),
            "started_at": func.coalesce(Job.started_at, now),
            "crashes": Job.crashes + 1,
            **_bump(now),
        },
    )


def _held_by(owner: str) -> tuple[ColumnElement[bool], ...]:
    """The job is running under ``owner``'s lease."""
    return (Job.status == JobStatus.RUNNING, Job.lease_owner == owner)


@repo_function
def renew_lease(
    session: Session, *, job_id: str, owner: str, lease_s: float, now: datetime | None = None
) -> bool:
    """Extend ``owner``'s lease; False when the job is no longer running under that owner (the
    lease expired and another worker took it: stop working on it). No version bump: clients
    see no change."""
    now = now or utcnow()
    return _update_job(session, job_id, *_held_by(owner),
                       values={"lease_expires_at": now + timedelta(seconds=lease_s)})


@repo_function
def release_job(
    session: Session, *, job_id: str, owner: str, now: datetime | None = None
) -> bool:
    """Give a running job back to the queue (graceful shutdown mid-job, a transient fault):
    queued, no lease, and the claim no longer counts as a crash."""
    now = now or utcnow()
    return _update_job(
        session,
        job_id,
        *_held_by(owner),
        values={
            "status": JobStatus.QUEUED,
            "lease_owner": None,
            "lease_expires_at": None,
            "crashes": one_crash_less(Job.crashes),
            **_bump(now),
        },
    )


def _failed_internally(now: datetime, message: str) -> dict[str, Any]:
    """The columns of a job that ends failed with ``internal_error``."""
    return {
        "status": JobStatus.FAILED,
        "failure_reason": FailureReason.INTERNAL_ERROR,
        "failure_message": message,
        "lease_owner": None,
        "lease_expires_at": None,
        "finished_at": now,
        "started_at": func.coalesce(Job.started_at, now),
        **_bump(now),
    }


@repo_function
def end_crashed_claim(
    session: Session,
    *,
    job_id: str,
    owner: str,
    max_crashes: int,
    failure_message: str,
    now: datetime | None = None,
) -> JobStatus | None:
    """End ``owner``'s claim of a job whose handling raised: the job fails with
    ``internal_error`` once ``max_crashes`` claims crashed, else goes back to the queue with
    the crash counted. Return the job's new status, or None when it is no longer ``owner``'s."""
    now = now or utcnow()
    held = _held_by(owner)
    if _update_job(session, job_id, *held, Job.crashes >= max_crashes,
                   values=_failed_internally(now, failure_message)):
        return JobStatus.FAILED
    if _update_job(session, job_id, *held, values={
            "status": JobStatus.QUEUED, "lease_owner": None, "lease_expires_at": None,
            **_bump(now)}):
        return JobStatus.QUEUED
    return None


@repo_function
def fail_crashed_job(
    session: Session,
    *,
    job_id: str,
    max_crashes: int,
    failure_message: str,
    now: datetime | None = None,
) -> bool:
    """Fail with ``internal_error`` a job that ``max_crashes`` claims left without an outcome
    (their handling raised or their workers died), if a claim could take it now. True when it
    did: the job is final and no handling runs again."""
    now = now or utcnow()
    return _update_job(session, job_id, _claimable(now), Job.crashes >= max_crashes,
                       values=_failed_internally(now, failure_message))


@repo_function
def record_progress(
    session: Session,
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
    return _update_job(session, job_id, *where, values=values)


@repo_function
def request_cancel(
    session: Session, *, job_id: str, tenant: str, now: datetime | None = None
) -> Job | None:
    """Cancel the tenant's job and return it (None if not found): a queued job becomes
    cancelled at once and never starts; a running one gets ``cancel_requested`` and its worker
    stops after the current step, as does a succeeded one's plan improvement (its plan stays);
    any other final job is left as it is."""
    now = now or utcnow()
    tenant_match = Job.tenant == tenant
    cancelled = _update_job(
        session,
        job_id,
        tenant_match,
        Job.status == JobStatus.QUEUED,
        values={
            "status": JobStatus.CANCELLED,
            "cancel_requested": True,
            "failure_reason": FailureReason.CANCELLED,
            "failure_message": "cancelled before it started",
            "finished_at": now,
            **_bump(now),
        },
    )
    if not cancelled:
        # A succeeded job whose plan is being improved keeps its plan; the search stops.
        _update_job(
            session,
            job_id,
            tenant_match,
            or_(Job.status == JobStatus.RUNNING,
                and_(Job.status == JobStatus.SUCCEEDED, Job.improvement.is_not(None))),
            Job.cancel_requested.is_(False),
            values={"cancel_requested": True, **_bump(now)},
        )
    return get_job.sync(session, job_id=job_id, tenant=tenant)


def one_crash_less(crashes: ColumnElement[int] | InstrumentedAttribute[int]
                    ) -> ColumnElement[int]:
    """A claim that ended in order no longer counts as a crash (never below zero)."""
    return case((crashes > 0, crashes - 1), else_=0)


@repo_function
def release_running_jobs(session: Session) -> int:
    """Put every running job back in the queue, unleased; return how many there were. Only for
    a process that is the only worker, at its start: their claims were a previous run's."""
    result = session.execute(
        update(Job)
        .where(Job.status == JobStatus.RUNNING)
        .values(status=JobStatus.QUEUED, lease_owner=None, lease_expires_at=None,
                version=Job.version + 1, updated_at=utcnow())
        .returning(Job.id)
    )
    return len(result.scalars().all())
