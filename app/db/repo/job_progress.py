"""A succeeded job's execution reports: the progress record, and the plan a replan from the
observed state put in place (a failed replan keeps the plan: the record says so), as one
conditional UPDATE on the version the report was checked against."""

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
    now: datetime | None = None,
) -> bool:
    """Record ``progress`` on the succeeded job at ``version``; with ``plan`` (steps, words,
    cost, planner config) it replaces the job's plan, which is otherwise kept (a failed replan
    is in the record). False when the job changed meanwhile (nothing written)."""
    now = now or utcnow()
    values: dict[str, Any] = {"progress": progress, **_bump(now)}
    if plan is not None:
        steps, words, cost, config = plan
        # Another problem's plan: the old plan's bound, proof and proposal say nothing of it.
        values |= {"plan": steps, "plan_words": words, "plan_cost": cost, "planner_config": config,
                   "plan_revision": Job.plan_revision + 1, "plan_lower_bound": None,
                   "plan_optimal": False, "proposed_plan": None}
    return _update_job(session, job_id, Job.version == version,
                       Job.status == JobStatus.SUCCEEDED, values=values)
