"""Taking over the plan improvements whose process died or stopped (issue 29).

A search holds a lease on its job (``app.pipeline.improve``). A sweeper (a worker's, or the
embedded API's) finds the succeeded jobs whose lease ran out and searches on for them with the
budget left: the budget less what the earlier processes searched (counted from each one's
start to its last renewal or its stop, so waiting for a turn counts too). A search taken over
``MAX_RESUMES`` times ends ``interrupted``: a task that kills its process each time it is
searched is not searched again.
"""

from __future__ import annotations

import asyncio
import logging
from datetime import datetime, timedelta
from typing import Any

from app.db import repo
from app.db.types import utcnow
from app.pipeline.improve import ImprovementState, Improver
from app.planning.improve import MIN_STEP_S

log = logging.getLogger("duplex.improve")

MAX_RESUMES = 2
"""Takeovers of one job's search; then it ends (a task may be what kills its process)."""


def resumed_state(state: dict[str, Any], *, stopped_at: datetime, now: datetime
                  ) -> dict[str, Any]:
    """The improvement ``state`` as another process goes on with it: running with the budget
    left, or ended (``finished`` when nothing is left, ``interrupted`` after ``MAX_RESUMES``).
    ``stopped_at``: when the last process stopped searching (its last renewal, at worst)."""
    resumes = int(state.get("resumes", 0))
    since = _parse(state.get("resumed_at") or state.get("started_at")) or stopped_at
    searched = float(state.get("searched_s", 0.0)) + max(0.0, (stopped_at - since).total_seconds())
    budget = float(state["budget_s"])
    base = {**state, "searched_s": round(min(searched, budget), 3), "finished_at": None,
            "reason": None}
    if resumes >= MAX_RESUMES:
        return {**base, "state": str(ImprovementState.INTERRUPTED),
                "finished_at": now.isoformat(),
                "reason": f"the process searching stopped {resumes + 1} times; the plan held "
                          "stands"}
    if budget - searched < MIN_STEP_S:
        return {**base, "state": str(ImprovementState.FINISHED), "finished_at": now.isoformat(),
                "reason": "the improvement budget was spent when the process searching stopped"}
    return {**base, "state": str(ImprovementState.RUNNING), "resumes": resumes + 1,
            "resumed_at": now.isoformat()}


def _parse(value: object) -> datetime | None:
    if not isinstance(value, str):
        return None
    try:
        return datetime.fromisoformat(value)
    except ValueError:
        return None


async def recover_improvements(improver: Improver, *, every_lease: bool = False) -> int:
    """Take over the searches whose lease ran out (``every_lease``: every leased one, for the
    only worker at its start) and search on here; returns how many go on."""
    ctx = improver.ctx
    async with ctx.sessions() as session:
        jobs = await repo.expired_improvements(session, every_lease=every_lease)
        found = [(job.id, job.lease_owner, job.lease_expires_at, job.improvement)
                 for job in jobs]
    resumed = 0
    for job_id, owner, expires_at, state in found:
        if owner is None or not isinstance(state, dict) or "budget_s" not in state:
            continue
        now = utcnow()
        stopped_at = _stopped_at(state, expires_at, ctx.lease_s, now)
        next_state = resumed_state(state, stopped_at=stopped_at, now=now)
        async with ctx.sessions() as session:
            taken = await repo.take_over_improvement(
                session, job_id=job_id, owner=owner, expires_at=expires_at,
                start=ctx.lease(next_state))
            if taken and next_state["state"] != ImprovementState.RUNNING:
                await repo.end_improvement(session, job_id=job_id, owner=ctx.owner,
                                           state=next_state)
            await session.commit()
        if taken and next_state["state"] == ImprovementState.RUNNING:
            log.info("plan improvement taken over", extra={"job_id": job_id, "from": owner})
            improver.begin(job_id, next_state)
            resumed += 1
    return resumed


def _stopped_at(state: dict[str, Any], expires_at: datetime | None, lease_s: float,
                now: datetime) -> datetime:
    """When the last search stopped: its recorded stop (a shutdown), else its last renewal."""
    if state.get("state") == ImprovementState.INTERRUPTED:
        recorded = _parse(state.get("finished_at"))
        if recorded is not None:
            return recorded
    if expires_at is None:
        return now
    return min(now, expires_at - timedelta(seconds=lease_s))


async def recover_forever(improver: Improver, *, interval_s: float) -> None:
    """``recover_improvements`` every ``interval_s`` until cancelled; a failed round is logged
    and the next tries again."""
    while True:
        await asyncio.sleep(interval_s)
        try:
            await recover_improvements(improver)
        except Exception:  # the database away a moment: the next round tries again
            log.exception("taking over plan improvements failed")
