"""A succeeded job's background plan improvement (``app.pipeline.improve``): its state, a
cheaper plan in place of the job's, a proposal once execution started, a proven bound, and a
client accepting a proposal. Each is one conditional UPDATE on the plan revision the search
started from, so a plan an execution replan (or an accepted proposal) put in place meanwhile is
never overwritten by a search of the old one."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime
from typing import Any

from sqlalchemy import ColumnElement, and_, or_, select
from sqlalchemy.orm import Session

from app.db.enums import JobStatus
from app.db.models import Job
from app.db.repo.function import repo_function
from app.db.repo.job_finish import ImprovementStart
from app.db.repo.jobs import _bump, _update_job
from app.db.types import utcnow


def _on_plan(revision: int) -> tuple[ColumnElement[bool], ...]:
    """The job still succeeded, not cancelled, with the plan of ``revision``."""
    return (Job.status == JobStatus.SUCCEEDED, Job.plan_revision == revision,
            Job.cancel_requested.is_(False))


def _held_by(owner: str) -> ColumnElement[bool]:
    """The improvement's lease is ``owner``'s (or, from before leases, nobody's)."""
    return or_(Job.lease_owner == owner, Job.lease_owner.is_(None))


def _leased(start: ImprovementStart) -> dict[str, Any]:
    return {"improvement": start.state, "lease_owner": start.owner,
            "lease_expires_at": start.lease_expires_at}


@repo_function
def start_improvement(session: Session, *, job_id: str, start: ImprovementStart,
                      now: datetime | None = None) -> bool:
    """Mark the succeeded job's improvement started, leased to ``start.owner``; False when one
    was started before (by another process, or an earlier run of this one) or the job is no
    longer succeeded."""
    return _update_job(session, job_id, Job.status == JobStatus.SUCCEEDED,
                       Job.improvement.is_(None), Job.cancel_requested.is_(False),
                       values={**_leased(start), **_bump(now or utcnow())})


@repo_function
def update_improvement(session: Session, *, job_id: str, owner: str, state: dict[str, Any],
                       now: datetime | None = None) -> bool:
    """Record ``owner``'s running improvement's state; False when another process holds it."""
    return _update_job(session, job_id, _held_by(owner),
                       values={"improvement": state, **_bump(now or utcnow())})


@repo_function
def renew_improvement(session: Session, *, job_id: str, owner: str, expires_at: datetime
                      ) -> bool:
    """Extend ``owner``'s lease on the job's improvement; False when it is no longer theirs
    (another process took it over, or it ended). Not a change a reader sees: no version bump."""
    return _update_job(session, job_id, Job.status == JobStatus.SUCCEEDED,
                       Job.lease_owner == owner, values={"lease_expires_at": expires_at})


@repo_function
def end_improvement(session: Session, *, job_id: str, owner: str, state: dict[str, Any],
                    now: datetime | None = None) -> bool:
    """Record how ``owner``'s improvement ended and drop its lease; False when another process
    holds it now (its search writes its own end)."""
    return _update_job(session, job_id, _held_by(owner),
                       values={"improvement": state, "lease_owner": None,
                               "lease_expires_at": None, **_bump(now or utcnow())})


@repo_function
def interrupt_improvement(session: Session, *, job_id: str, owner: str, state: dict[str, Any],
                          now: datetime | None = None) -> bool:
    """Record that ``owner``'s search stopped with its process, its lease run out at once: the
    next sweep (another process's, or this one's at its next start) takes the search over."""
    at = now or utcnow()
    return _update_job(session, job_id, _held_by(owner),
                       values={"improvement": state, "lease_owner": owner,
                               "lease_expires_at": at, **_bump(at)})


@repo_function
def expired_improvements(session: Session, *, now: datetime | None = None,
                         every_lease: bool = False, limit: int = 100) -> Sequence[Job]:
    """Succeeded jobs whose improvement's lease ran out, oldest first: the process searching
    died. ``every_lease``: any still leased (a process that is the only worker, at its start:
    every lease is a previous run's)."""
    leased = and_(Job.status == JobStatus.SUCCEEDED, Job.lease_owner.is_not(None))
    if not every_lease:
        leased = and_(leased, Job.lease_expires_at < (now or utcnow()))
    statement = select(Job).where(leased).order_by(Job.created_at, Job.id).limit(limit)
    return session.scalars(statement).all()


@repo_function
def take_over_improvement(session: Session, *, job_id: str, owner: str,
                          expires_at: datetime | None, start: ImprovementStart,
                          now: datetime | None = None) -> bool:
    """Take the improvement ``expired_improvements`` found from its dead ``owner`` (the lease
    that ran out at ``expires_at``), in ``start``'s state; False when someone else did, or it
    ended meanwhile."""
    same_lease = (Job.lease_expires_at.is_(None) if expires_at is None
                  else Job.lease_expires_at == expires_at)
    return _update_job(session, job_id, Job.status == JobStatus.SUCCEEDED,
                       Job.lease_owner == owner, same_lease,
                       values={**_leased(start), **_bump(now or utcnow())})


@repo_function
def replace_plan(session: Session, *, job_id: str, revision: int, plan: list[str],
                 words: list[str], cost: float, config: str, lower_bound: float | None,
                 optimal: bool, improvement: dict[str, Any] | None = None,
                 now: datetime | None = None) -> bool:
    """Put a cheaper plan in place of the job's plan of ``revision``: only while no progress
    was reported on it and its cost is higher; ``improvement``, when given, is the search's
    state with the new plan in it (the same UPDATE). False when nothing was written."""
    also = {} if improvement is None else {"improvement": improvement}
    return _update_job(
        session, job_id, *_on_plan(revision), Job.progress.is_(None), Job.plan_cost > cost,
        values={"plan": plan, "plan_words": words, "plan_cost": cost, "planner_config": config,
                "plan_revision": revision + 1, "plan_lower_bound": lower_bound,
                "plan_optimal": optimal, "proposed_plan": None, **also,
                **_bump(now or utcnow())})


@repo_function
def propose_plan(session: Session, *, job_id: str, revision: int, proposal: dict[str, Any],
                 now: datetime | None = None) -> bool:
    """Offer ``proposal`` (a plan of the job's problem cheaper than its plan of ``revision``,
    and than any earlier proposal: the caller's search is bounded by it) beside the job's
    plan, in place of any earlier proposal. False when nothing was written."""
    return _update_job(session, job_id, *_on_plan(revision), Job.plan_cost > proposal["cost"],
                       values={"proposed_plan": proposal, **_bump(now or utcnow())})


@repo_function
def record_bound(session: Session, *, job_id: str, revision: int, lower_bound: float,
                 optimal: bool, now: datetime | None = None) -> bool:
    """Record that no plan of the job's problem costs less than ``lower_bound`` (``optimal``:
    the plan of ``revision`` costs exactly that), never lowering a bound already recorded.
    False when nothing was written."""
    higher = or_(Job.plan_lower_bound.is_(None), Job.plan_lower_bound < lower_bound)
    return _update_job(session, job_id, *_on_plan(revision), higher if not optimal else
                       or_(higher, Job.plan_optimal.is_(False)),
                       values={"plan_lower_bound": lower_bound, "plan_optimal": optimal,
                               **_bump(now or utcnow())})


@repo_function
def accept_proposal(session: Session, *, job_id: str, version: int, proposal: dict[str, Any],
                    now: datetime | None = None) -> bool:
    """Make ``proposal`` (the job's proposed plan, as read at ``version``) the job's plan: the
    plan's revision grows, the proposal and the progress record go (the new plan is executed
    from its first step). False when the job changed since ``version``."""
    return _update_job(
        session, job_id, Job.version == version, Job.status == JobStatus.SUCCEEDED,
        Job.proposed_plan.is_not(None),
        values={"plan": proposal["plan"], "plan_words": proposal["plan_words"],
                "plan_cost": proposal["cost"], "planner_config": proposal["config"],
                "plan_lower_bound": proposal["lower_bound"], "plan_optimal": proposal["optimal"],
                "plan_revision": Job.plan_revision + 1, "proposed_plan": None, "progress": None,
                **_bump(now or utcnow())})
