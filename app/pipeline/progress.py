"""Execution feedback (``POST /v1/jobs/{id}/progress``): a robot reports a step of a succeeded
job's plan as done or failed, with what it observes.

The observation is the *whole* observed state (every fact true now), as structured facts in the
extraction format (``{"objects": [...], "init": [...]}``) or a scene graph the domain maps; text
is refused (no extractor runs here). The expected state is the structured plan's state after
step k (done) or after step k-1 (failed). A failed step, or an observed state that differs from
the expected one, starts a replan: a new attempt of the job (kind ``execution_replan``) planning
the job's goal from the observed state (the expected state when no observation came) with the
fast path's planner limits, under the planner slots, validated from that state. A plan found
becomes the job's plan. None found leaves the job ``succeeded`` with the plan the robot is
executing, and the record says ``replan_failed`` with the attempt's reason: the robot is told its
plan no longer fits the world, and nothing it holds is taken away. A report is checked as an
extraction would be (Level 1: names, types, counts, limits) before anything is stored, so a
malformed one changes nothing. A report equal to the last recorded one is answered again
without any change.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from sqlalchemy.ext.asyncio import AsyncSession

from app.db import repo
from app.db.enums import JobStatus
from app.db.errors import SeqTakenError
from app.db.models import Job
from app.db.types import utcnow
from app.outcomes import ExecutionState, Extractor, RoundKind, System
from app.pipeline.context import UseCaseContext
from app.pipeline.domains import resolve_job_domain
from app.pipeline.errors import InvalidReportError, StatusConflictError
from app.pipeline.evaluate import PlannerBudget
from app.pipeline.fast import run_planner_step
from app.pipeline.job_plan import job_structured_plan
from app.pipeline.observation import read_observation
from app.pipeline.records import Attempt
from app.pipeline.store import store_attempt
from app.planning import (
    Diagnostic,
    DomainSpec,
    Extraction,
    PlanningError,
    Severity,
    TaskSource,
    check_extraction,
)

MAX_LISTED_FACTS = 50
"""How many differing facts a diagnostic's message names (the subject lists them all)."""


class StepStatus(StrEnum):
    DONE = "done"
    FAILED = "failed"


@dataclass(frozen=True)
class ProgressReport:
    step: int
    """1-based, in the job's current plan."""
    status: StepStatus
    observation: Any = None


@dataclass(frozen=True)
class StateDifference:
    missing: tuple[str, ...]
    """Facts expected after the step but not observed."""
    unexpected: tuple[str, ...]
    """Facts observed but not expected."""

    @property
    def empty(self) -> bool:
        return not self.missing and not self.unexpected


@dataclass(frozen=True)
class ProgressOutcome:
    job: Job
    attempts: int
    replanned: bool
    repeated: bool
    difference: StateDifference | None
    attempt_seq: int | None = None


def fingerprint(report: ProgressReport) -> str:
    body = {"step": report.step, "status": str(report.status), "observation": report.observation}
    return hashlib.sha256(json.dumps(body, sort_keys=True, default=str).encode()).hexdigest()


def _fact(predicate: str, args: Iterable[str]) -> str:
    return "(" + " ".join((predicate.lower(), *(a.lower() for a in args))) + ")"


def observed_state(spec: DomainSpec, observation: Any, known_objects: Iterable[str]
                   ) -> tuple[frozenset[str], Extraction]:
    """The observed facts (``(pred a b)`` strings) and the observation's facts. Raises
    ``InvalidReportError`` for text, unknown predicates, wrong arities and unknown objects."""
    try:
        read = read_observation(spec, observation)
    except PlanningError as exc:
        raise InvalidReportError(f"observation: {exc}") from exc
    if read.facts is None:
        raise InvalidReportError(
            "the observation of a progress report must be the observed state as structured facts "
            "({\"objects\": [...], \"init\": [...]}) or a scene graph, not text")
    facts = read.facts
    objects = {o.lower() for o in known_objects} | {o.name.lower() for o in facts.objects}
    states: set[str] = set()
    for fact in facts.init:
        declared = spec.model.predicates.get(fact.predicate.lower())
        if declared is None:
            raise InvalidReportError(f"observation: unknown predicate '{fact.predicate}' in domain "
                                     f"'{spec.id}' (known: {', '.join(sorted(spec.model.predicates))})")
        if declared.arity != len(fact.args):
            raise InvalidReportError(f"observation: '{fact.predicate}' takes {declared.arity} "
                                     f"argument(s), got {len(fact.args)}")
        strangers = [a for a in fact.args if a.lower() not in objects]
        if strangers:
            raise InvalidReportError(f"observation: unknown object(s) {', '.join(strangers)}: neither "
                                     "in the job's problem nor in the observation's objects")
        if fact.negated:
            raise InvalidReportError("observation: a state lists the facts that hold; no negations")
        states.add(_fact(fact.predicate, fact.args))
    return frozenset(states), facts


def checked_replan(spec: DomainSpec, found: Extraction, facts: Extraction,
                   observed: frozenset[str]) -> dict[str, Any]:
    """The replan's extraction, held to Level 1 as any extraction is: ``InvalidReportError``
    naming what does not fit (a name that is not one name, an unknown type, a limit), so that a
    report the planner could never take is refused before anything is stored."""
    raw = _replan_extraction(found, facts, observed)
    try:
        checked = check_extraction(spec.model, raw)
    except PlanningError as exc:
        raise InvalidReportError(f"observation: {exc}") from exc
    errors = [d.message for d in checked.diagnostics if d.severity is Severity.ERROR]
    if errors:
        shown = "; ".join(errors[:5]) + (f" (and {len(errors) - 5} more)" if len(errors) > 5 else "")
        raise InvalidReportError(f"observation: {shown}")
    return raw


def _difference(expected: frozenset[str], observed: frozenset[str]) -> StateDifference:
    return StateDifference(tuple(sorted(expected - observed)), tuple(sorted(observed - expected)))


def _diagnostic(report: ProgressReport, difference: StateDifference) -> Diagnostic:
    parts = [f"step {report.step} reported {report.status}"]
    if difference.missing:
        parts.append("expected but not observed: " + " ".join(difference.missing[:MAX_LISTED_FACTS]))
    if difference.unexpected:
        parts.append("observed but not expected: " + " ".join(difference.unexpected[:MAX_LISTED_FACTS]))
    subject = (*difference.missing, *difference.unexpected)
    return Diagnostic(3, "execution_diverged", "; ".join(parts), Severity.WARNING, subject=subject)


def _replan_extraction(found: Extraction, facts: Extraction, observed: frozenset[str]) -> dict[str, Any]:
    """The job's objects and goal, with the observed state as the initial state."""
    objects = {o.name.lower(): o for o in found.objects}
    for o in facts.objects:
        objects.setdefault(o.name.lower(), o)
    init = [{"predicate": f[1:-1].split()[0], "args": f[1:-1].split()[1:]} for f in sorted(observed)]
    return {"objects": [o.to_json() for o in objects.values()], "init": init,
            "goal": [g.to_json() for g in found.goal]}


async def _found_extraction(session: AsyncSession, job: Job) -> tuple[Extraction, str | None]:
    attempts = ([] if job.plan is None else
                await repo.list_plan_attempts(session, job_id=job.id, plan=job.plan))
    found = next((a for a in attempts if a.checked_extraction is not None), None)
    if found is None or found.checked_extraction is None:
        raise StatusConflictError(f"job '{job.id}' keeps no extraction its plan was found on",
                                  JobStatus(job.status))
    return Extraction.from_json(found.checked_extraction), found.revision_id


def _record(report: ProgressReport, *, outcome: ExecutionState, attempt_seq: int | None,
            failure: tuple[str, str] | None = None) -> dict[str, Any]:
    reason, message = failure if failure is not None else (None, None)
    return {"step": report.step, "status": str(report.status), "at": utcnow().isoformat(),
            "replanned": outcome is not ExecutionState.ON_PLAN, "outcome": str(outcome),
            "attempt": attempt_seq, "failure_reason": reason, "failure_message": message,
            "report": fingerprint(report)}


async def report_progress(ctx: UseCaseContext, *, job_id: str, tenant: str,
                          report: ProgressReport) -> ProgressOutcome | None:
    """Take the report; None when the tenant has no such job. Raises ``StatusConflictError``
    (the job's status, a changed job), ``InvalidReportError`` and ``NoPlannerSlotError``."""
    async with ctx.sessions() as session:
        job = await repo.get_job(session, job_id=job_id, tenant=tenant)
        if job is None:
            return None
        status = JobStatus(job.status)
        if status is not JobStatus.SUCCEEDED:
            raise StatusConflictError(
                f"job '{job.id}' is {status}: only a succeeded job has a plan to execute", status)
        if job.progress is not None and job.progress.get("report") == fingerprint(report):
            return ProgressOutcome(job, await repo.count_attempts(session, job_id=job.id),
                                   replanned=False, repeated=True, difference=None,
                                   attempt_seq=job.progress.get("attempt"))
        plan = await job_structured_plan(session, ctx.library, job)
        if not 1 <= report.step <= len(plan.steps):
            raise InvalidReportError(f"step {report.step} is not in the job's plan: its steps are "
                                     f"1..{len(plan.steps)}")
        spec = await resolve_job_domain(session, ctx.library, job)
        if spec is None:
            raise StatusConflictError(f"the domain '{job.domain_id}' is no longer registered", status)
        found, revision_id = await _found_extraction(session, job)
        version = job.version
    reached = report.step if report.status is StepStatus.DONE else report.step - 1
    expected = frozenset(_fact(a.predicate, a.args) for a in plan.state_at(reached))
    if report.observation is None:
        observed, facts = expected, Extraction()
    else:
        observed, facts = await asyncio.to_thread(
            observed_state, spec, report.observation, (o.name for o in found.objects))
    difference = _difference(expected, observed)
    if report.status is StepStatus.DONE and difference.empty:
        return await _settle(ctx, job, version, report, difference, None)
    raw = await asyncio.to_thread(checked_replan, spec, found, facts, observed)
    budget = PlannerBudget(limits=ctx.settings.fast_limits())
    start = Attempt(system=System.FAST, round=0, kind=RoundKind.EXECUTION_REPLAN,
                    extractor=Extractor.OBSERVATION, raw_extraction=raw,
                    diagnostics=(_diagnostic(report, difference),))
    source = TaskSource(job.task, frozenset(o["name"] for o in raw["objects"]))
    attempt = await run_planner_step(ctx.fast.planner_slots, spec, start, raw, source=source,
                                     budget=budget, cancel=None, bounded_wait=True)
    return await _settle(ctx, job, version, report, difference, (attempt, revision_id))


async def _raced(session: AsyncSession, job: Job, report: ProgressReport) -> ProgressOutcome:
    """The job changed while the report was taken: the same report taken by a concurrent
    request is a repeat; anything else is a 409 (read the job, report again)."""
    fresh = await repo.get_job(session, job_id=job.id, tenant=job.tenant)
    if fresh is not None and fresh.progress is not None \
            and fresh.progress.get("report") == fingerprint(report):
        return ProgressOutcome(fresh, await repo.count_attempts(session, job_id=job.id),
                               replanned=False, repeated=True, difference=None,
                               attempt_seq=fresh.progress.get("attempt"))
    status = JobStatus.SUCCEEDED if fresh is None else JobStatus(fresh.status)
    raise StatusConflictError(f"job '{job.id}' changed while the report was taken: read it and "
                              "report again", status)


async def _settle(ctx: UseCaseContext, job: Job, version: int, report: ProgressReport,
                  difference: StateDifference, replan: tuple[Attempt, str | None] | None
                  ) -> ProgressOutcome:
    """Store the replan attempt (if any) and the record in one transaction, on ``version``."""
    async with ctx.sessions() as session:
        seq: int | None = None
        plan: tuple[list[str], list[str], float | None, str | None] | None = None
        failure: tuple[str, str] | None = None
        outcome = ExecutionState.ON_PLAN
        if replan is not None:
            attempt, revision_id = replan
            try:
                await store_attempt(session, job_id=job.id, attempt=attempt,
                                    parent_revision_id=revision_id)
            except SeqTakenError:
                await session.rollback()
                return await _raced(session, job, report)
            seq = await repo.count_attempts(session, job_id=job.id)
            if attempt.succeeded:
                outcome = ExecutionState.REPLANNED
                cost = attempt.validation.cost if attempt.validation else None
                plan = (list(attempt.plan), list(attempt.plan_words),
                        None if cost is None else float(cost),
                        attempt.solve.config if attempt.solve else None)
            else:
                outcome = ExecutionState.REPLAN_FAILED
                failure = (str(attempt.failure_reason),
                           f"no plan from the state observed after step {report.step}: "
                           f"{attempt.failure_message}")
        record = _record(report, outcome=outcome, attempt_seq=seq, failure=failure)
        written = await repo.record_execution(session, job_id=job.id, version=version,
                                              progress=record, plan=plan)
        if not written:
            await session.rollback()
            return await _raced(session, job, report)
        await session.commit()
        fresh = await repo.get_job(session, job_id=job.id, tenant=job.tenant)
        count = await repo.count_attempts(session, job_id=job.id)
    assert fresh is not None  # written in this transaction; jobs are never deleted alone
    if replan is not None and fresh.webhook_url and ctx.slow.notify is not None:
        ctx.spawn(ctx.slow.notify(fresh.id))
    return ProgressOutcome(fresh, count, replanned=replan is not None, repeated=False,
                           difference=difference, attempt_seq=seq)
