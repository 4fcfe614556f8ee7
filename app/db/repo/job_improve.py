"""A succeeded job's background plan improvement (``app.pipeline.improve``): its state, a
cheaper plan in place of the job's, a proposal once execution started, a proven bound, and a
client accepting a proposal. Each is one conditional UPDATE on the plan revision the search
started from, so a plan an execution replan (or an accepted proposal) put in place meanwhile is
never overwritten by a search of the old one."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import ColumnElement, or_
from sqlalchemy.orm import Session

from app.db.enums import JobStatus
from app.db.models import Job
from app.db.repo.function import repo_function
from app.db.repo.jobs import _bump, _update_job
from app.db.types import utcnow


def _on_plan(revision: int) -> tuple[ColumnElement[bool], ...]:
    """The job still succeeded, not cancelled, with the plan of ``revision``."""
    return (Job.status == JobStatus.SUCCEEDED, Job.plan_revision == revision,
            Job.cancel_requested.is_(False))


@repo_function
def start_improvement(session: Session, *, job_id: str, state: dict[str, Any],
                      now: datetime | None = None) -> bool:
    """Mark the succeeded job's improvement started; False when one was started before (by
    another process, or an earlier run of this one) or the job is no longer succeeded."""
    return _update_job(session, job_id, Job.status == JobStatus.SUCCEEDED,
                       Job.improvement.is_(None), Job.cancel_requested.is_(False),
                       values={"improvement": state, **_bump(now or utcnow())})


@repo_function
def update_improvement(session: Session, *, job_id: str, state: dict[str, Any],
                       now: datetime | None = None) -> bool:
    """Record the improvement's state (running, or how it ended)."""
    return _update_job(session, job_id, values={"improvement": state, **_bump(now or utcnow())})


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
