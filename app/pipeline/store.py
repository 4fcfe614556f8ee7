"""Store an attempt with everything it produced, in the caller's transaction.

One attempt row, its problem revision (parent = the previous revision, if the text changed),
its LLM calls and its diagnostics: the append-only history a dashboard replays. Written once
against a synchronous ``Session``: async callers await ``store_attempt`` (a repository
function); the fast path ends with ``settle_fast``, which runs ``settle_fast_attempt`` whole in
one transaction of ``app.db.unit_of_work`` or, on PostgreSQL, the same write as one statement
(``finish_with_history``, chosen here and nowhere else).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sqlalchemy.orm import Session

from app.db.enums import AttemptOutcome, JobStatus
from app.db.errors import SeqTakenError
from app.db.models import Job
from app.db.repo import finish_with_history, history, jobs
from app.db.repo.function import repo_function
from app.db.repo.history_rows import (
    HistoryRows,
    attempt_values,
    diagnostic_values,
    llm_call_values,
    revision_values,
)
from app.db.repo.job_finish import Finish, ImprovementStart, finish_values, run_finish
from app.db.types import utcnow
from app.db.unit_of_work import Transactions
from app.outcomes import FailureReason, RoundKind, System
from app.pipeline.policy import NoRepair
from app.pipeline.records import Attempt
from app.planning import Extraction


@dataclass(frozen=True)
class StoredAttempt:
    attempt_id: str
    revision_id: str | None
    revision_is_new: bool


def revision_source(attempt: Attempt) -> str:
    if attempt.kind is RoundKind.FAST:
        return "mapper"
    return f"{attempt.kind.value}_round_{attempt.round}"


def history_rows(*, job_id: str, attempt: Attempt, revision_id: str | None,
                 parent_revision_id: str | None) -> HistoryRows:
    """The attempt's rows. ``revision_id`` names a stored revision with the attempt's text;
    without one, a text makes a new revision (child of ``parent_revision_id``)."""
    revision: dict[str, Any] | None = None
    if revision_id is None and attempt.problem_pddl is not None:
        revision = revision_values(
            job_id=job_id, source=revision_source(attempt), pddl=attempt.problem_pddl,
            round=attempt.round, parent_id=parent_revision_id,
        )
        revision_id = str(revision["id"])
    solve = attempt.solve
    # An attempt that kept no times of its own (a step that sets none) is dated when stored.
    finished_at = attempt.finished_at or utcnow()
    started_at = min(attempt.started_at or finished_at, finished_at)
    row = attempt_values(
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
        failure_reason=attempt.failure_reason,
        revision_id=revision_id,
        failure_message=attempt.failure_message or None,
        plan_words=list(attempt.plan_words) or None,
        timings=dict(attempt.timings),
        started_at=started_at,
        finished_at=finished_at,
        corroboration=None if attempt.corroboration is None else attempt.corroboration.to_json(),
    )
    calls = tuple(
        llm_call_values(
            job_id=job_id, attempt_id=row["id"],
            purpose="extract" if attempt.kind is RoundKind.FAST else "repair",
            model=call.model, base_url=call.base_url, messages=list(call.messages),
            response_format=call.response_format, raw_response=call.raw_response,
            parsed=_jsonable(call.parsed), parse_error=call.parse_error,
            prompt_tokens=call.prompt_tokens, completion_tokens=call.completion_tokens,
            latency_s=call.latency_s, retries=call.retries, status_code=call.status_code,
            error=call.error,
        )
        for call in attempt.llm_calls
    )
    diagnostics = diagnostic_values(job_id=job_id, attempt_id=row["id"],
                                    diagnostics=attempt.diagnostics)
    return HistoryRows(revision, row, calls, tuple(diagnostics))


def _stored(rows: HistoryRows) -> StoredAttempt:
    revision_id = rows.attempt["revision_id"]
    return StoredAttempt(str(rows.attempt["id"]), None if revision_id is None else str(revision_id),
                         rows.revision is not None)


@repo_function
def store_attempt(
    session: Session, *, job_id: str, attempt: Attempt, parent_revision_id: str | None,
) -> StoredAttempt:
    """Insert the attempt's rows. A problem text identical to an earlier revision of the job is
    not stored again: the attempt points at the existing revision."""
    existing = None
    # With no parent the job has no revision yet: nothing to compare against.
    if attempt.problem_pddl is not None and parent_revision_id is not None:
        existing = history.find_revision_by_text.sync(session, job_id=job_id,
                                                      pddl=attempt.problem_pddl)
    rows = history_rows(job_id=job_id, attempt=attempt,
                        revision_id=None if existing is None else existing.id,
                        parent_revision_id=parent_revision_id)
    history.insert_history(session, rows)
    return _stored(rows)


def success_finish(*, job_id: str, owner: str, attempt: Attempt, system: System,
                   rounds_used: int | None = None,
                   improvement: ImprovementStart | None = None) -> Finish:
    """Finishing the job as succeeded with the attempt's validated plan (``improvement``: the
    state of the plan improvement starting with it)."""
    validation = attempt.validation
    return finish_values(
        job_id=job_id, owner=owner, status=JobStatus.SUCCEEDED, system=system,
        plan=list(attempt.plan), plan_words=list(attempt.plan_words),
        plan_cost=float(validation.cost) if validation and validation.cost is not None else None,
        planner_config=attempt.solve.config if attempt.solve else None, rounds_used=rounds_used,
        corroborated=None if attempt.corroboration is None else attempt.corroboration.corroborated,
        improvement=improvement,
    )


@repo_function
def store_success(session: Session, *, job_id: str, owner: str, attempt: Attempt,
                  system: System, rounds_used: int | None = None) -> Job | None:
    """Finish the job as succeeded with the attempt's validated plan (None: the job was
    already final, or no longer ``owner``'s)."""
    return run_finish(session, success_finish(
        job_id=job_id, owner=owner, attempt=attempt, system=system, rounds_used=rounds_used))


def _fast_finish(job_id: str, attempt: Attempt, owner: str,
                 no_repair: NoRepair | None,
                 improvement: ImprovementStart | None = None) -> Finish | None:
    """How the fast path's attempt finishes its job: succeeded (``improvement``: as
    ``success_finish``'s), cancelled when the client hung up, or failed with the attempt's own
    reason when ``no_repair`` says no repair can run; None when the job goes on to the slow
    system."""
    if attempt.succeeded:
        return success_finish(job_id=job_id, owner=owner, attempt=attempt, system=System.FAST,
                              improvement=improvement)
    if attempt.failure_reason is FailureReason.CANCELLED:
        return finish_values(
            job_id=job_id, owner=owner, status=JobStatus.CANCELLED,
            system=System.FAST, failure_reason=FailureReason.CANCELLED,
            failure_message="the client disconnected before the fast path finished",
        )
    if no_repair is not None:
        return finish_values(
            job_id=job_id, owner=owner, status=JobStatus.FAILED, system=System.FAST,
            failure_reason=attempt.failure_reason, failure_message=attempt.failure_message,
            repair_skipped=no_repair.why, rounds_used=0,
        )
    return None


def _fast_rows(job_id: str, attempt: Attempt) -> HistoryRows:
    # The fast attempt is the job's first: a text is its first revision.
    return history_rows(job_id=job_id, attempt=attempt, revision_id=None,
                        parent_revision_id=None)


def settle_fast_attempt(session: Session, *, job_id: str, attempt: Attempt, owner: str,
                        no_repair: NoRepair | None = None) -> Job | None:
    """Store the fast path's attempt and settle its job: finished (``_fast_finish``) or
    released for the slow system. Returns the finished job; None when the job was handed on,
    or was no longer ``owner``'s to finish."""
    return _settle_step_by_step(session, job_id=job_id, owner=owner,
                                finish=_fast_finish(job_id, attempt, owner, no_repair),
                                rows=_fast_rows(job_id, attempt))


def _settle_step_by_step(session: Session, *, job_id: str, owner: str,
                         finish: Finish | None, rows: HistoryRows) -> Job | None:
    # The job's row is changed first: on PostgreSQL that UPDATE also holds the row lock the
    # history appends need, which then costs no round trip of its own (``unit_of_work``).
    finished: Job | None = None
    if finish is not None:
        finished = run_finish(session, finish)
    else:
        jobs.record_progress.sync(session, job_id=job_id, owner=owner, rounds_used=0,
                                  system=System.FAST)
        jobs.release_job.sync(session, job_id=job_id, owner=owner)
    history.insert_history(session, rows)
    return finished


async def settle_fast(transactions: Transactions, *, job_id: str, attempt: Attempt,
                      owner: str, no_repair: NoRepair | None = None,
                      improvement: ImprovementStart | None = None) -> Job | None:
    """``settle_fast_attempt`` at the least cost: on PostgreSQL a finish and its history are
    one statement (``finish_with_history``), sent without a transaction around it
    (``run_one_statement``). Whatever that leaves unwritten, and every other case, is settled
    step by step in a transaction. ``no_repair``: the policy's word that no repair can run
    for the failed ``attempt`` (``app.pipeline.policy``): the job then fails at once.
    ``improvement``: the state a succeeded job's plan improvement starts in."""
    finish = _fast_finish(job_id, attempt, owner, no_repair, improvement)
    rows = _fast_rows(job_id, attempt)
    # A job handed on to the slow system takes two UPDATEs: no single statement to try.
    if (finish is not None and transactions.dialect == "postgresql"
            and finish_with_history.fits(rows)):
        try:
            finished = await transactions.run_one_statement(
                finish_with_history.finish_with_history, finish, rows)
        except SeqTakenError:
            # A concurrent append took the seq (nothing was written): step by step, the
            # job's lock comes first.
            finished = None
        if finished is not None:
            return finished
        # Nothing was written (the UPDATE matched nothing, or the seq was taken): the same
        # rows go step by step, where the history is appended under the job's lock.
    return await transactions.run(_settle_step_by_step, job_id=job_id, owner=owner,
                                  finish=finish, rows=rows)


def _jsonable(value: object) -> object:
    if isinstance(value, Extraction):
        return value.to_json()
    return value
