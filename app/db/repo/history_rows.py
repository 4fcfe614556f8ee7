"""The rows of a job's history (attempts, problem revisions, LLM calls, diagnostics, webhook
deliveries) as plain values, each built once for every way it is written: an append
(``history``), the fast path's settle (``app.pipeline.store``) and the one-statement finish
(``finish_with_history``).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from app.db.enums import AttemptOutcome, Extractor, FailureReason, RoundKind, System
from app.db.models import new_id
from app.db.types import utcnow
from app.planning import Diagnostic


def attempt_values(
    *,
    job_id: str,
    system: System,
    round: int,
    kind: RoundKind,
    outcome: AttemptOutcome,
    extractor: Extractor | None = None,
    model: str | None = None,
    extraction: Any | None = None,
    checked_extraction: Any | None = None,
    planner_outcome: str | None = None,
    planner_output: dict[str, Any] | None = None,
    plan: list[str] | None = None,
    validation: dict[str, Any] | None = None,
    failure_reason: FailureReason | None = None,
    failure_message: str | None = None,
    plan_words: list[str] | None = None,
    revision_id: str | None = None,
    started_at: datetime | None = None,
    finished_at: datetime | None = None,
    timings: dict[str, Any] | None = None,
    corroboration: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A finished attempt's row, with a new id; ``seq`` is left to the insert."""
    now = utcnow()
    return {
        "id": new_id(),
        "job_id": job_id,
        "system": system,
        "round": round,
        "kind": kind,
        "outcome": outcome,
        "extractor": extractor,
        "model": model,
        "extraction": extraction,
        "checked_extraction": checked_extraction,
        "planner_outcome": planner_outcome,
        "planner_output": planner_output,
        "plan": plan,
        "validation": validation,
        "failure_reason": failure_reason,
        "failure_message": failure_message,
        "plan_words": plan_words,
        "revision_id": revision_id,
        "started_at": started_at or now,
        "finished_at": finished_at or now,
        "timings": timings,
        "corroboration": corroboration,
    }


def pddl_sha256(pddl: str) -> str:
    return hashlib.sha256(pddl.encode("utf-8")).hexdigest()


def revision_values(
    *,
    job_id: str,
    source: str,
    pddl: str,
    round: int = 0,
    parent_id: str | None = None,
    now: datetime | None = None,
) -> dict[str, Any]:
    """A problem PDDL revision's row, with a new id and its parent; ``seq`` is left to the
    insert."""
    return {
        "id": new_id(),
        "job_id": job_id,
        "parent_id": parent_id,
        "source": source,
        "round": round,
        "pddl": pddl,
        "sha256": pddl_sha256(pddl),
        "created_at": now or utcnow(),
    }


def llm_call_values(
    *,
    job_id: str,
    purpose: str,
    model: str,
    base_url: str,
    messages: Any,
    attempt_id: str | None = None,
    response_format: str | None = None,
    raw_response: str | None = None,
    parsed: Any | None = None,
    parse_error: str | None = None,
    prompt_tokens: int | None = None,
    completion_tokens: int | None = None,
    latency_s: float | None = None,
    retries: int = 0,
    status_code: int | None = None,
    error: str | None = None,
    created_at: datetime | None = None,
) -> dict[str, Any]:
    """One LLM call's row, with a new id."""
    return {
        "id": new_id(),
        "job_id": job_id,
        "attempt_id": attempt_id,
        "purpose": purpose,
        "model": model,
        "base_url": base_url,
        "messages": messages,
        "response_format": response_format,
        "raw_response": raw_response,
        "parsed": parsed,
        "parse_error": parse_error,
        "prompt_tokens": prompt_tokens,
        "completion_tokens": completion_tokens,
        "latency_s": latency_s,
        "retries": retries,
        "status_code": status_code,
        "error": error,
        "created_at": created_at or utcnow(),
    }


def diagnostic_values(
    *,
    job_id: str,
    diagnostics: Iterable[Diagnostic],
    attempt_id: str | None = None,
    now: datetime | None = None,
) -> list[dict[str, Any]]:
    """Diagnostics' rows in the order given (``seq`` keeps it: they share ``created_at``)."""
    now = now or utcnow()
    return [
        {
            "id": new_id(),
            "job_id": job_id,
            "attempt_id": attempt_id,
            "seq": index,
            "level": diagnostic.level,
            "code": diagnostic.code,
            "severity": str(diagnostic.severity),
            "message": diagnostic.message,
            "subject": list(diagnostic.subject),
            "suggest": list(diagnostic.suggest) or None,
            "created_at": now,
        }
        for index, diagnostic in enumerate(diagnostics)
    ]


def webhook_delivery_values(
    *,
    job_id: str,
    url: str,
    attempt_no: int,
    payload_sha256: str,
    status_code: int | None = None,
    error: str | None = None,
) -> dict[str, Any]:
    """One webhook delivery attempt's row, with a new id."""
    return {
        "id": new_id(),
        "job_id": job_id,
        "url": url,
        "attempt_no": attempt_no,
        "payload_sha256": payload_sha256,
        "status_code": status_code,
        "error": error,
        "created_at": utcnow(),
    }


@dataclass(frozen=True)
class HistoryRows:
    """What one attempt adds to a job's history, as rows with their ids: a new problem
    revision (None when the attempt has no text, or reuses a stored one), the attempt (whose
    ``revision_id`` names the revision), and its LLM calls and diagnostics (whose
    ``attempt_id`` names the attempt)."""

    revision: dict[str, Any] | None
    attempt: dict[str, Any]
    llm_calls: tuple[dict[str, Any], ...]
    diagnostics: tuple[dict[str, Any], ...]
