"""A succeeded job's plan, step by step: the structured plan (app.planning.export) of the plan the
job stores, on the problem of the attempt that found it and the job's domain (built-in or the
tenant's registered one), with the domain's glossary for the plain-words lines."""

from __future__ import annotations

import asyncio

from sqlalchemy.ext.asyncio import AsyncSession

from app.db import repo
from app.db.enums import JobStatus
from app.db.models import Job
from app.pipeline.domains import resolve_job_domain
from app.pipeline.errors import StatusConflictError
from app.planning import DomainLibrary, DomainSpec, PlanningError
from app.planning.export import StructuredPlan, structured_plan
from app.planning.model.pddl import parse_task


def _build(spec: DomainSpec, problem_pddl: str, plan: list[str]) -> StructuredPlan:
    return structured_plan(parse_task(spec.pddl_text, problem_pddl), plan, spec.glossary)


async def job_structured_plan(session: AsyncSession, library: DomainLibrary, job: Job
                              ) -> StructuredPlan:
    """Return the job's plan as the validator steps it. Raises ``StatusConflictError`` when it
    has none to export: it has not succeeded, or what its plan was found on (its problem, its
    domain as registered now) is gone or no longer fits it."""
    status = JobStatus(job.status)
    if status is not JobStatus.SUCCEEDED or job.plan is None:
        raise StatusConflictError(f"job '{job.id}' is {status}: only a succeeded job has a plan",
                                  status)
    attempts = await repo.list_plan_attempts(session, job_id=job.id, plan=job.plan,
                                             with_revisions=True)
    found = next((a for a in attempts if a.revision is not None), None)
    if found is None or found.revision is None:
        raise StatusConflictError(f"job '{job.id}' keeps no problem its plan was found on",
                                  status)
    spec = await resolve_job_domain(session, library, job)
    if spec is None:
        raise StatusConflictError(
            f"the domain '{job.domain_id}' of job '{job.id}' is no longer registered", status)
    problem, plan = found.revision.pddl, list(job.plan)
    try:
        # Parsing and stepping a large task takes a while: off the event loop.
        return await asyncio.to_thread(_build, spec, problem, plan)
    except PlanningError as exc:
        raise StatusConflictError(
            f"the plan of job '{job.id}' does not run on the domain '{job.domain_id}' as it is "
            f"registered: {exc}", status) from exc
