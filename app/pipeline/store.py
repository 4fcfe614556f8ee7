"""Store an attempt with everything it produced, in the caller's transaction.

One attempt row, its problem revision (parent = the previous revision, if the text changed),
its LLM calls and its diagnostics: the append-only history a dashboard replays.
"""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy.ext.asyncio import AsyncSession

from app.db import repo
from app.db.enums import AttemptOutcome
from app.pipeline.records import Attempt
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


async def store_attempt(
    session: AsyncSession, *, job_id: str, attempt: Attempt, parent_revision_id: str | None,
) -> StoredAttempt:
    """Insert the attempt's rows. A problem text identical to an earlier revision of the job is
    not stored again: the attempt points at the existing revision."""
    revision_id: str | None = None
    is_new = False
    if attempt.problem_pddl is not None:
        # With no parent the job has no revision yet: nothing to compare against.
        existing = None if parent_revision_id is None else await repo.find_revision_by_text(
            session, job_id=job_id, pddl=attempt.problem_pddl)
        if existing is not None:
            revision_id = existing.id
        else:
            revision = await repo.add_revision(
                session, job_id=job_id, source=revision_source(attempt),
                pddl=attempt.problem_pddl, round=attempt.round, parent_id=parent_revision_id,
            )
            revision_id, is_new = revision.id, True
    solve = attempt.solve
    row = await repo.add_attempt(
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
        await repo.add_llm_call(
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
        await repo.add_diagnostics(session, job_id=job_id, attempt_id=row.id,
                                   diagnostics=attempt.diagnostics)
    return StoredAttempt(row.id, revision_id, is_new)


def _jsonable(value: object) -> object:
    if isinstance(value, Extraction):
        return value.to_json()
    return value
