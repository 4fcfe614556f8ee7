"""How stored rows are shown over HTTP."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from app.db.models import Attempt, Job


def _ts(value: datetime | None) -> str | None:
    return value.isoformat() if value else None


def etag(job: Job) -> str:
    return f'W/"{job.id}-{job.version}"'


def job_view(job: Job, *, attempts: int | None = None) -> dict[str, Any]:
    return {
        "id": job.id,
        "status": str(job.status),
        "system": str(job.system) if job.system else None,
        "domain": job.domain_id,
        "task": job.task,
        "failure_reason": job.failure_reason,
        "failure_message": job.failure_message,
        "repair_skipped": job.repair_skipped,
        "plan": job.plan,
        "plan_words": job.plan_words,
        "cost": job.plan_cost,
        "planner_config": job.planner_config,
        "rounds_used": job.rounds_used,
        "attempts": attempts,
        "cancel_requested": job.cancel_requested,
        "version": job.version,
        "created_at": _ts(job.created_at),
        "updated_at": _ts(job.updated_at),
        "started_at": _ts(job.started_at),
        "finished_at": _ts(job.finished_at),
        "links": {
            "self": f"/v1/jobs/{job.id}",
            "attempts": f"/v1/jobs/{job.id}/attempts",
            "events": f"/v1/jobs/{job.id}/events",
        },
    }


def attempt_view(attempt: Attempt) -> dict[str, Any]:
    revision = attempt.revision
    return {
        "id": attempt.id,
        "seq": attempt.seq,
        "system": str(attempt.system),
        "round": attempt.round,
        "kind": attempt.kind,
        "extractor": attempt.extractor,
        "model": attempt.model,
        "outcome": str(attempt.outcome),
        "failure_reason": attempt.failure_reason,
        "failure_message": attempt.failure_message,
        "plan_words": attempt.plan_words,
        "extraction": attempt.extraction,
        "checked_extraction": attempt.checked_extraction,
        "planner_outcome": attempt.planner_outcome,
        "planner_output": attempt.planner_output,
        "plan": attempt.plan,
        "validation": attempt.validation,
        "timings": attempt.timings or {},
        "started_at": _ts(attempt.started_at),
        "finished_at": _ts(attempt.finished_at),
        "revision": None if revision is None else {
            "id": revision.id, "seq": revision.seq, "parent_id": revision.parent_id,
            "source": revision.source, "round": revision.round, "pddl": revision.pddl,
            "sha256": revision.sha256,
        },
        "llm_calls": [
            {
                "id": c.id, "purpose": c.purpose, "model": c.model, "base_url": c.base_url,
                "messages": c.messages, "response_format": c.response_format,
                "raw_response": c.raw_response, "parsed": c.parsed, "parse_error": c.parse_error,
                "prompt_tokens": c.prompt_tokens, "completion_tokens": c.completion_tokens,
                "latency_s": c.latency_s, "retries": c.retries, "status_code": c.status_code,
                "error": c.error,
            }
            for c in attempt.llm_calls
        ],
        "diagnostics": [
            {"level": d.level, "code": d.code, "severity": d.severity, "message": d.message,
             "subject": d.subject}
            for d in attempt.diagnostics
        ],
    }
