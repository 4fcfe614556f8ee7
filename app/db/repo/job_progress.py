"""A succeeded job's execution reports: the progress record, and the plan a replan from the
observed state put in place (or the failure when none was found), as one conditional UPDATE
on the version the report was checked against."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy.orm import Session

from app.db.enums import JobStatus
from app.db.models import Job
from app.db.repo.function import repo_function
from app.db.repo.jobs import _bump, _update_job
from app.db.types import utcnow


@repo_function
def record_execution(
    session: Session,
    *,
    job_id: str,
    version: int,
    progress: dict[str, Any],
    plan: tuple[list[str], list[str], float | None, str | None] | None = None,
    failure: tuple[str, str] | None = None,
    now: datetime | None = None,
) -> bool:
    """Record ``progress`` on the succeeded job at ``version``; with ``plan`` (steps, words,
    cost, planner config) it replaces the job's plan; with ``failure`` (reason, message) the job
    fails and loses its plan. False when the job changed meanwhile (nothing written)."""
    now = now or utcnow()
    values: dict[str, Any] = {"progress": progress, **_bump(now)}
    if plan is not None:
        steps, words, cost, config = plan
        values |= {"plan": steps, "plan_words": words, "plan_cost": cost, "planner_config": config}
    if failure is not None:
        values |= {"status": JobStatus.FAILED, "failure_reason": failure[0],
                   "failure_message": failure[1], "plan": None, "plan_words": None,
                   "plan_cost": None, "finished_at": now}
    return _update_job(session, job_id, Job.version == version,
                       Job.status == JobStatus.SUCCEEDED, values=values)
