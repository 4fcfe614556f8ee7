"""A job's final UPDATE: built once per shape, run by ``finish_job`` and by the fast path's
settle (``app.pipeline.store``), and the head of the one-statement finish
(``finish_with_history``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from datetime import datetime
from typing import Any, cast

from sqlalchemy import BindParameter, Table, bindparam, func, update
from sqlalchemy.engine import Row
from sqlalchemy.orm import Session
from sqlalchemy.orm.util import identity_key
from sqlalchemy.sql.dml import ReturningUpdate

from app.db.enums import FINAL_STATUSES, FailureReason, JobStatus, System
from app.db.models import Job
from app.db.repo.function import row_writer
from app.db.repo.jobs import one_crash_less
from app.db.types import utcnow
from app.db.unit_of_work import note_updated

_JOBS = cast(Table, Job.__table__)


@dataclass(frozen=True)
class ImprovementStart:
    """The state a succeeded job's plan improvement starts in (``app.pipeline.improve``) and
    the lease of the process that searches: held in the job's lease columns while it improves,
    so a sweeper can tell an improvement whose process died (``expired_improvements``)."""

    state: dict[str, Any]
    owner: str
    lease_expires_at: datetime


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
    failure_reason: FailureReason | None = None,
    failure_message: str | None = None,
    repair_skipped: str | None = None,
    plan: list[str] | None = None,
    plan_words: list[str] | None = None,
    plan_cost: float | None = None,
    planner_config: str | None = None,
    corroborated: bool | None = None,
    rounds_used: int | None = None,
    improvement: ImprovementStart | None = None,
    now: datetime | None = None,
) -> Finish:
    """The UPDATE that puts a job in its final state with its result and drops its lease. It
    matches nothing when the job is already final or (``owner`` given) no longer held by
    ``owner``: a final state is never overwritten. ``repair_skipped``: why no repair ran, for
    a job that failed with its attempt's own reason. ``improvement``: the plan improvement that
    starts with a succeeded job, its state and lease set in the same UPDATE."""
    if status not in FINAL_STATUSES:
        raise ValueError(f"{status!r} is not a final status")
    statement = _finish_statement(owner is not None, system is not None, rounds_used is not None,
                                  improvement is not None)
    parameters: dict[str, Any] = {
        "f_id": job_id, "f_owner": owner, "f_now": now or utcnow(), "f_status": status,
        "f_failure_reason": failure_reason,
        "f_failure_message": failure_message, "f_repair_skipped": repair_skipped,
        "f_plan": plan, "f_plan_words": plan_words,
        "f_plan_cost": plan_cost, "f_planner_config": planner_config, "f_system": system,
        "f_corroborated": corroborated,
        "f_rounds_used": rounds_used,
    }
    if improvement is not None:
        parameters |= {"f_improvement": improvement.state, "f_lease_owner": improvement.owner,
                       "f_lease_expires_at": improvement.lease_expires_at}
    return Finish(job_id, statement, parameters)


def finished_job(session: Session, finish: Finish, row: Row[Any] | None) -> Job | None:
    """The job as ``finish`` left it (``row``: what its RETURNING gave; None if it matched
    nothing), as a copy outside the session; any copy the session holds is expired."""
    if row is None:
        return None
    note_updated(session, finish.job_id)
    held = session.identity_map.get(identity_key(Job, finish.job_id))
    if held is not None:
        session.expire(held)
    return Job(**row._mapping)


def run_finish(session: Session, finish: Finish) -> Job | None:
    row = session.connection().execute(finish.statement, finish.parameters).one_or_none()
    return finished_job(session, finish, row)


finish_job = row_writer(
    finish_values, run_finish,
    doc="Put a job in its final state with its result and drop its lease (``finish_values``); "
    "return the job as updated (``finished_job``), or None when the job is already final or "
    "no longer ``owner``'s.")


_FINISH_SETS = ("status", "failure_reason", "failure_message", "repair_skipped", "plan",
                "plan_words", "plan_cost", "planner_config", "corroborated")


@functools.cache
def _finish_statement(by_owner: bool, sets_system: bool, sets_rounds: bool,
                      sets_improvement: bool = False) -> ReturningUpdate[Any]:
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
    if sets_improvement:
        values |= {name: param(name)
                   for name in ("improvement", "lease_owner", "lease_expires_at")}
    if by_owner:
        # The owner's claim ends in order: no crash. The fast path's job, never claimed, is at 0.
        values["crashes"] = one_crash_less(columns.crashes)
    return update(_JOBS).where(*where).values(**values).returning(*columns)
