"""Store an attempt with everything it produced, in the caller's transaction.

One attempt row, its problem revision (parent = the previous revision, if the text changed),
its LLM calls and its diagnostics: the append-only history a dashboard replays. Written once
against a synchronous ``Session``: async callers use ``store_attempt``; the fast path runs
``settle_fast_attempt`` whole in one transaction of ``app.db.transactions``.
"""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy.orm import Session

from app.db.enums import AttemptOutcome, JobStatus
from app.db.enums import System as DBSystem
from app.db.models import Job
from app.db.repo import history_sync, jobs_sync
from app.db.repo.bridge import on_async
from app.pipeline.records import Attempt, FailureReason
from app.planning.extraction import Extraction


@dataclass(frozen=True)
class StoredAttempt:
    attempt_id: str
    revision_id: str | None
    revision_is_new: bool


def revision_source(attempt: Attempt) -> str:
    if attempt.kind == "fast":
        return "mapper"
    return f"{attempt.kind}_round_{attempt.round}"


def write_attempt(
    session: Session, *, job_id: str, attempt: Attempt, parent_revision_id: str | None,
) -> StoredAttempt:
    """Insert the attempt's rows. A problem text identical to an earlier revision of the job is
    not stored again: the attempt points at the existing revision."""
    revision_id: str | None = None
    is_new = False
    if attempt.problem_pddl is not None:
        # With no parent the job has no revision yet: nothing to compare against.
        existing = None if parent_revision_id is None else history_sync.find_revision_by_text(
            session, job_id=job_id, pddl=attempt.problem_pddl)
        if existing is not None:
            revision_id = existing.id
        else:
            revision = history_sync.add_revision(
                session, job_id=job_id, source=revision_source(attempt),
                pddl=attempt.problem_pddl, round=attempt.round, parent_id=parent_revision_id,
            )
            revision_id, is_new = revision.id, True
    solve = attempt.solve
    row = history_sync.add_attempt(
        session,
        job_id=job_id,
        system=attempt.system,
        round=attempt.round,
        kind=attempt.kind,
        outcome=AttemptOutcome.SUCCEEDED if attempt.succeeded else AttemptOutcome.FAILED,
        extractor=attempt.extractor,
        model=attempt.model,
        extraction=_jsonable(attempt.raw_extraction),
        checked_extraction=attempt.extraction.to_json() if attempt.extraction else None,
        planner_outcome=str(solve.outcome) if solve else None,
        planner_output=None if solve is None else {
            "config": solve.config, "message": solve.message, "exit_code": solve.exit_code,
            "planner_time_s": solve.planner_time_s, "translate_time_s": solve.translate_time_s,
            "search_time_s": solve.search_time_s, "cost": solve.cost,
            "stdout": solve.stdout, "stderr": solve.stderr,
        },
        plan=list(attempt.plan) or (list(solve.plan) if solve else None),
        validation=attempt.validation.to_json() if attempt.validation else None,
        failure_reason=str(attempt.failure_reason) if attempt.failure_reason else None,
        revision_id=revision_id,
        failure_message=attempt.failure_message or None,
        plan_words=list(attempt.plan_words) or None,
        timings=dict(attempt.timings),
    )
    for call in attempt.llm_calls:
        history_sync.add_llm_call(
            session, job_id=job_id, attempt_id=row.id,
            purpose="extract" if attempt.kind == "fast" else "repair",
            model=call.model, base_url=call.base_url, messages=list(call.messages),
            response_format=call.response_format, raw_response=call.raw_response,
            parsed=_jsonable(call.parsed), parse_error=call.parse_error,
            prompt_tokens=call.prompt_tokens, completion_tokens=call.completion_tokens,
            latency_s=call.latency_s, retries=call.retries, status_code=call.status_code,
            error=call.error,
        )
    if attempt.diagnostics:
        history_sync.add_diagnostics(session, job_id=job_id, attempt_id=row.id,
                                   diagnostics=attempt.diagnostics)
    return StoredAttempt(row.id, revision_id, is_new)


store_attempt = on_async(write_attempt)


def write_success(session: Session, *, job_id: str, owner: str, attempt: Attempt,
                  system: DBSystem, rounds_used: int | None = None) -> Job | None:
    """Finish the job as succeeded with the attempt's validated plan (None: the job was
    already final, or no longer ``owner``'s)."""
    validation = attempt.validation
    return jobs_sync.finish_job(
        session, job_id=job_id, owner=owner, status=JobStatus.SUCCEEDED, system=system,
        plan=list(attempt.plan), plan_words=list(attempt.plan_words),
        plan_cost=float(validation.cost) if validation and validation.cost is not None else None,
        planner_config=attempt.solve.config if attempt.solve else None, rounds_used=rounds_used,
    )


store_success = on_async(write_success)


def settle_fast_attempt(session: Session, *, job_id: str, attempt: Attempt,
                        owner: str) -> Job | None:
    """Store the fast path's attempt and settle its job: finished (succeeded, or cancelled when
    the client hung up) or released for the slow system. Returns the finished job; None when
    the job was handed on, or was no longer ``owner``'s to finish.

    The job's row is changed first: on PostgreSQL that UPDATE also holds the row lock the
    history appends need, which then costs no round trip of its own (``row_locks``)."""
    finished: Job | None = None
    if attempt.succeeded:
        finished = write_success(session, job_id=job_id, owner=owner, attempt=attempt,
                                 system=DBSystem.FAST)
    elif attempt.failure_reason is FailureReason.CANCELLED:
        finished = jobs_sync.finish_job(
            session, job_id=job_id, owner=owner, status=JobStatus.CANCELLED,
            system=DBSystem.FAST, failure_reason=str(FailureReason.CANCELLED),
            failure_message="the client disconnected before the fast path finished",
        )
    else:
        jobs_sync.record_progress(session, job_id=job_id, owner=owner, rounds_used=0,
                                  system=DBSystem.FAST)
        jobs_sync.release_job(session, job_id=job_id, owner=owner)
    write_attempt(session, job_id=job_id, attempt=attempt, parent_revision_id=None)
    return finished


def _jsonable(value: object) -> object:
    if isinstance(value, Extraction):
        return value.to_json()
    return value
