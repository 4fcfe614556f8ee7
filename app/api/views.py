"""How stored rows are shown over HTTP: the response bodies (validated once, here) and the
headers that go with them."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from fastapi import Response

from app.api.schemas import (
    AttemptOut,
    DiagnosticOut,
    FastOut,
    JobLinks,
    JobOut,
    LlmCallOut,
    PlanOut,
    RevisionOut,
    Suggestion,
)
from app.db.enums import JobStatus
from app.db.models import Attempt, Job
from app.pipeline.submit import Submitted


def _ts(value: datetime | None) -> str | None:
    return value.isoformat() if value else None


def etag(job: Job) -> str:
    return f'W/"{job.id}-{job.version}"'


def _progress(record: dict[str, Any] | None) -> dict[str, Any] | None:
    """The shown part of a job's progress record (its report fingerprint stays inside)."""
    if record is None:
        return None
    shown = {k: record.get(k) for k in ("step", "status", "at", "replanned", "attempt",
                                         "failure_reason", "failure_message")}
    # Records from before replan_failed existed: a replan then either replaced the plan or failed the job.
    shown["outcome"] = record.get("outcome") or ("replanned" if record.get("replanned") else "on_plan")
    return shown


def _job_fields(job: Job, attempts: int | None) -> dict[str, Any]:
    return {
        "id": job.id,
        "status": job.status,
        "system": job.system,
        "domain": job.domain_id,
        "domain_version": job.domain_version,
        "task": job.task,
        "failure_reason": job.failure_reason,
        "failure_message": job.failure_message,
        "repair_skipped": job.repair_skipped,
        "plan": job.plan,
        "plan_words": job.plan_words,
        "cost": job.plan_cost,
        "lower_bound": job.plan_lower_bound,
        "optimal": bool(job.plan_optimal),
        "plan_revision": job.plan_revision if job.plan is not None else None,
        "improvement": job.improvement,
        "proposed_plan": job.proposed_plan,
        "planner_config": job.planner_config,
        "corroborated": job.corroborated,
        "rounds_used": job.rounds_used,
        "attempts": attempts,
        "cancel_requested": job.cancel_requested,
        "progress": _progress(job.progress),
        "version": job.version,
        "created_at": _ts(job.created_at),
        "updated_at": _ts(job.updated_at),
        "started_at": _ts(job.started_at),
        "finished_at": _ts(job.finished_at),
        "links": JobLinks(self=f"/v1/jobs/{job.id}", attempts=f"/v1/jobs/{job.id}/attempts",
                          events=f"/v1/jobs/{job.id}/events",
                          plan=f"/v1/jobs/{job.id}/plan" if job.status == JobStatus.SUCCEEDED
                          else None),
    }


def job_out(job: Job, *, attempts: int | None = None) -> JobOut:
    return JobOut(**_job_fields(job, attempts))


def job_headers(response: Response, job: Job, *, location: bool = False) -> None:
    """A job's status code (200 when final, else 202: still being planned) and headers."""
    response.status_code = 200 if JobStatus(job.status).is_final else 202
    response.headers["ETag"] = etag(job)
    if location:
        response.headers["Location"] = f"/v1/jobs/{job.id}"


def plan_out(submitted: Submitted) -> PlanOut:
    """The answer to ``POST /v1/plans``; present with ``exclude_unset``: a replay has no
    ``extractor`` and ``fast``, a fresh answer no ``idempotent_replay``."""
    fields = _job_fields(submitted.job, submitted.attempts)
    fast = submitted.fast
    if fast is None:
        return PlanOut(**fields, idempotent_replay=True)
    return PlanOut(**fields, extractor=fast.extractor, fast=FastOut(
        succeeded=fast.succeeded,
        failure_reason=fast.failure_reason,
        failure_message=fast.failure_message,
        timings={k: round(v, 4) for k, v in fast.timings.items()},
        diagnostics=[DiagnosticOut(**d.to_json()) for d in fast.diagnostics]))


def attempt_out(attempt: Attempt) -> AttemptOut:
    revision = attempt.revision
    return AttemptOut(
        id=attempt.id, seq=attempt.seq, system=attempt.system, round=attempt.round,
        kind=attempt.kind, extractor=attempt.extractor, model=attempt.model,
        outcome=attempt.outcome, failure_reason=attempt.failure_reason,
        failure_message=attempt.failure_message, plan_words=attempt.plan_words,
        extraction=attempt.extraction, checked_extraction=attempt.checked_extraction,
        planner_outcome=attempt.planner_outcome, planner_output=attempt.planner_output,
        plan=attempt.plan, validation=attempt.validation, timings=attempt.timings or {},
        corroboration=attempt.corroboration,
        started_at=_ts(attempt.started_at), finished_at=_ts(attempt.finished_at),
        revision=None if revision is None else RevisionOut(
            id=revision.id, seq=revision.seq, parent_id=revision.parent_id,
            source=revision.source, round=revision.round, pddl=revision.pddl,
            sha256=revision.sha256),
        llm_calls=[
            LlmCallOut(
                id=c.id, purpose=c.purpose, model=c.model, base_url=c.base_url,
                messages=c.messages, response_format=c.response_format,
                raw_response=c.raw_response, parsed=c.parsed, parse_error=c.parse_error,
                prompt_tokens=c.prompt_tokens, completion_tokens=c.completion_tokens,
                latency_s=c.latency_s, retries=c.retries, status_code=c.status_code,
                error=c.error)
            for c in attempt.llm_calls
        ],
        diagnostics=[
            DiagnosticOut(level=d.level, code=d.code, severity=d.severity, message=d.message,
                          subject=d.subject,
                          suggest=[Suggestion(add=fact) for fact in d.suggest] if d.suggest else None)
            for d in attempt.diagnostics
        ],
    )
