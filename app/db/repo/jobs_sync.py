"""Jobs' state changes and single-job reads in synchronous form, on a ``Session``.

``jobs`` wraps each for ``AsyncSession`` callers (``run_sync``); the fast path calls them as
they are, in one worker-thread transaction (``app.db.transactions``). Every state change is a
single conditional UPDATE statement: see the package docstring.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from datetime import datetime, timedelta
from typing import Any, cast

from sqlalchemy import (
    BindParameter,
    ColumnElement,
    Table,
    and_,
    bindparam,
    case,
    func,
    or_,
    select,
    update,
)
from sqlalchemy.engine import Row
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import InstrumentedAttribute, Session
from sqlalchemy.orm.util import identity_key
from sqlalchemy.sql.dml import ReturningUpdate

from app.db.enums import FINAL_STATUSES, FailureReason, JobStatus, System
from app.db.errors import IdempotencyKeyTakenError
from app.db.models import Job, new_id
from app.db.repo import row_locks
from app.db.repo.bridge import with_session
from app.db.types import utcnow

_JOBS = cast(Table, Job.__table__)


def _bump(now: datetime) -> dict[str, Any]:
    """The columns every job state change sets."""
    return {"version": Job.version + 1, "updated_at": now}


def lease_expired(now: datetime) -> ColumnElement[bool]:
    # A running job without a lease has no worker that could ever finish it: claimable.
    return or_(Job.lease_expires_at.is_(None), Job.lease_expires_at < now)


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
    row_locks.note_updated(session, job_id)
    return True


def _reload(session: Session, *where: ColumnElement[bool]) -> Job | None:
    """Select one job, overwriting any stale copy in the session's identity map."""
    statement = select(Job).where(*where).execution_options(populate_existing=True)
    return session.scalars(statement).one_or_none()


def create_job(
    session: Session,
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


def get_job(session: Session, *, job_id: str, tenant: str) -> Job | None:
    """Return the tenant's job, or None (also for another tenant's job: the API answers 404)."""
    return _reload(session, Job.id == job_id, Job.tenant == tenant)


def load_job(session: Session, *, job_id: str) -> Job | None:
    """Return a job whatever its tenant: for workers and the sweeper, never for the API."""
    return _reload(session, Job.id == job_id)


def find_job_by_idempotency_key(
    session: Session, *, tenant: str, idempotency_key: str
) -> Job | None:
    return _reload(session, Job.tenant == tenant, Job.idempotency_key == idempotency_key)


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


def renew_lease(
    session: Session, *, job_id: str, owner: str, lease_s: float, now: datetime | None = None
) -> bool:
    """Extend ``owner``'s lease; False when the job is no longer running under that owner (the
    lease expired and another worker took it: stop working on it). No version bump: clients
    see no change."""
    now = now or utcnow()
    return _update_job(session, job_id, *_held_by(owner),
                       values={"lease_expires_at": now + timedelta(seconds=lease_s)})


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
            "crashes": _one_crash_less(Job.crashes),
            **_bump(now),
        },
    )


def _failed_internally(now: datetime, message: str) -> dict[str, Any]:
    """The columns of a job that ends failed with ``internal_error``."""
    return {
        "status": JobStatus.FAILED,
        "failure_reason": str(FailureReason.INTERNAL_ERROR),
        "failure_message": message,
        "lease_owner": None,
        "lease_expires_at": None,
        "finished_at": now,
        "started_at": func.coalesce(Job.started_at, now),
        **_bump(now),
    }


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


@dataclass(frozen=True)
class Finish:
    """A job's final UPDATE ... RETURNING with its parameters, ready to run."""

    job_id: str
    statement: ReturningUpdate[Any]
    parameters: dict[str, Any]


def finish_values(
    *,
    job_id: str,
    status: JobStatus,
    owner: str | None = None,
    system: System | None = None,
    failure_reason: FailureReason | str | None = None,
    failure_message: str | None = None,
    repair_skipped: str | None = None,
    plan: list[str] | None = None,
    plan_words: list[str] | None = None,
    plan_cost: float | None = None,
    planner_config: str | None = None,
    rounds_used: int | None = None,
    now: datetime | None = None,
) -> Finish:
    """The UPDATE that puts a job in its final state with its result and drops its lease. It
    matches nothing when the job is already final or (``owner`` given) no longer held by
    ``owner``: a final state is never overwritten. ``repair_skipped``: why no repair ran, for
    a job that failed with its attempt's own reason."""
    if status not in FINAL_STATUSES:
        raise ValueError(f"{status!r} is not a final status")
    statement = _finish_statement(owner is not None, system is not None, rounds_used is not None)
    parameters = {
        "f_id": job_id, "f_owner": owner, "f_now": now or utcnow(), "f_status": status,
        "f_failure_reason": None if failure_reason is None else str(failure_reason),
        "f_failure_message": failure_message, "f_repair_skipped": repair_skipped,
        "f_plan": plan, "f_plan_words": plan_words,
        "f_plan_cost": plan_cost, "f_planner_config": planner_config, "f_system": system,
        "f_rounds_used": rounds_used,
    }
    return Finish(job_id, statement, parameters)


def finished_job(session: Session, finish: Finish, row: Row[Any] | None) -> Job | None:
    """The job as ``finish`` left it (``row``: what its RETURNING gave; None if it matched
    nothing), as a copy outside the session; any copy the session holds is expired."""
    if row is None:
        return None
    row_locks.note_updated(session, finish.job_id)
    held = session.identity_map.get(identity_key(Job, finish.job_id))
    if held is not None:
        session.expire(held)
    return Job(**row._mapping)


def run_finish(session: Session, finish: Finish) -> Job | None:
    row = session.connection().execute(finish.statement, finish.parameters).one_or_none()
    return finished_job(session, finish, row)


finish_job = with_session(
    finish_values, run_finish,
    "Put a job in its final state with its result and drop its lease (``finish_values``); "
    "return the job as updated (``finished_job``), or None when the job is already final or "
    "no longer ``owner``'s.")


_FINISH_SETS = ("status", "failure_reason", "failure_message", "repair_skipped", "plan",
                "plan_words", "plan_cost", "planner_config")


@functools.cache
def _finish_statement(by_owner: bool, sets_system: bool,
                      sets_rounds: bool) -> ReturningUpdate[Any]:
    """``finish_job``'s UPDATE ... RETURNING, built once per shape with every value a bound
    parameter: the fast path ends with it, and building it anew cost more than running it. A
    Core statement on the table: the ORM's bulk-update path costs about twice the statement."""
    columns = _JOBS.c

    def param(name: str) -> BindParameter[Any]:
        column = "started_at" if name == "now" else name
        return bindparam(f"f_{name}", type_=columns[column].type)

    # Not NOT IN: its list is an "expanding" parameter, which SQLAlchemy renders into the SQL
    # text anew at every execution; one comparison per final status is plain parameters.
    where = [columns.id == param("id"),
             *(columns.status != status for status in sorted(FINAL_STATUSES))]
    if by_owner:
        where.append(columns.lease_owner == bindparam("f_owner", type_=columns.lease_owner.type))
    values: dict[str, Any] = {name: param(name) for name in _FINISH_SETS}
    values |= {
        "lease_owner": None, "lease_expires_at": None, "finished_at": param("now"),
        "started_at": func.coalesce(columns.started_at, param("now")),
        "version": columns.version + 1, "updated_at": param("now"),
    }
    if sets_system:
        values["system"] = param("system")
    if sets_rounds:
        values["rounds_used"] = param("rounds_used")
    if by_owner:
        # The owner's claim ends in order: no crash. The fast path's job, never claimed, is at 0.
        values["crashes"] = _one_crash_less(columns.crashes)
    return update(_JOBS).where(*where).values(**values).returning(*columns)


def _one_crash_less(crashes: ColumnElement[int] | InstrumentedAttribute[int]
                    ) -> ColumnElement[int]:
    """A claim that ended in order no longer counts as a crash (never below zero)."""
    return case((crashes > 0, crashes - 1), else_=0)


def request_cancel(
    session: Session, *, job_id: str, tenant: str, now: datetime | None = None
) -> Job | None:
    """Cancel the tenant's job and return it (None if not found): a queued job becomes
    cancelled at once and never starts; a running one gets ``cancel_requested`` and its worker
    stops after the current step; a final job is left as it is."""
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
            "failure_reason": str(FailureReason.CANCELLED),
            "failure_message": "cancelled before it started",
            "finished_at": now,
            **_bump(now),
        },
    )
    if not cancelled:
        _update_job(
            session,
            job_id,
            tenant_match,
            Job.status == JobStatus.RUNNING,
            Job.cancel_requested.is_(False),
            values={"cancel_requested": True, **_bump(now)},
        )
    return get_job(session, job_id=job_id, tenant=tenant)
