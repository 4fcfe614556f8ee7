"""The writes of a job's history (and the revision lookup they need), synchronous, on a
``Session``: ``history`` wraps each for ``AsyncSession`` callers; the fast path calls them in
one worker-thread transaction. Rows are inserted, never updated.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Iterable
from dataclasses import dataclass
from datetime import datetime
from typing import Any, cast

from sqlalchemy import BindParameter, ScalarSelect, Table, bindparam, func, insert, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session
from sqlalchemy.sql.dml import ReturningInsert

from app.db.enums import AttemptOutcome, FailureReason, System
from app.db.errors import JobNotFoundError
from app.db.models import Attempt, DiagnosticRow, Job, LlmCall, ProblemRevision, new_id
from app.db.repo import row_locks
from app.db.repo.bridge import with_session
from app.db.types import utcnow
from app.planning import Diagnostic

_ATTEMPTS = cast(Table, Attempt.__table__)
_REVISIONS = cast(Table, ProblemRevision.__table__)
_LLM_CALLS = cast(Table, LlmCall.__table__)
_DIAGNOSTICS = cast(Table, DiagnosticRow.__table__)


@dataclass(frozen=True)
class Appended:
    """A history row as inserted: its id and its place in the job's sequence."""

    id: str
    seq: int


def next_seq(table: Table, job_id: BindParameter[str]) -> ScalarSelect[int]:
    """1 + the job's highest ``seq`` in ``table`` so far, as a subquery."""
    return (
        select(func.coalesce(func.max(table.c.seq), 0) + 1)
        .where(table.c.job_id == job_id)
        .scalar_subquery()
    )


@functools.cache
def _next_seq_insert(table: Table) -> ReturningInsert[tuple[str, int]]:
    """INSERT ... RETURNING (id, seq) into ``table``, numbered ``next_seq`` for the job given by
    the ``seq_job_id`` parameter (``job_id`` names the column). A Core statement on the table,
    compiled once: the ORM's bulk-insert machinery costs several times the statement itself,
    and nothing needs the row as an ORM object."""
    seq = next_seq(table, bindparam("seq_job_id", type_=table.c.job_id.type))
    return insert(table).values(seq=seq).returning(table.c.id, table.c.seq)


def _insert_with_next_seq(session: Session, table: Table, values: dict[str, Any]) -> Appended:
    """Insert a row whose ``seq`` is 1 + the job's highest so far; return its id and seq.

    The seq is computed inside the INSERT itself (one statement: atomic under SQLite's single
    writer). On PostgreSQL two transactions could still compute the same max, so the job row
    is locked first, once a transaction (``row_locks``); SQLite has no row locks and needs no
    round trip for one. The UNIQUE(job_id, seq) constraint is the last guard either way.
    """
    job_id = values["job_id"]
    row_locks.lock_job(session, job_id)
    try:
        parameters = {"seq_job_id": job_id, **values}
        row = session.connection().execute(_next_seq_insert(table), parameters).one()
        return Appended(str(row.id), int(row.seq))
    except IntegrityError as exc:
        if session.get(Job, job_id) is None:
            raise JobNotFoundError(job_id) from exc
        raise


def attempt_values(
    *,
    job_id: str,
    system: System,
    round: int,
    kind: str,
    outcome: AttemptOutcome,
    extractor: str | None = None,
    model: str | None = None,
    extraction: Any | None = None,
    checked_extraction: Any | None = None,
    planner_outcome: str | None = None,
    planner_output: dict[str, Any] | None = None,
    plan: list[str] | None = None,
    validation: dict[str, Any] | None = None,
    failure_reason: FailureReason | str | None = None,
    failure_message: str | None = None,
    plan_words: list[str] | None = None,
    revision_id: str | None = None,
    started_at: datetime | None = None,
    finished_at: datetime | None = None,
    timings: dict[str, Any] | None = None,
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
        "failure_reason": None if failure_reason is None else str(failure_reason),
        "failure_message": failure_message,
        "plan_words": plan_words,
        "revision_id": revision_id,
        "started_at": started_at or now,
        "finished_at": finished_at or now,
        "timings": timings,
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


def find_revision_by_text(
    session: Session, *, job_id: str, pddl: str
) -> ProblemRevision | None:
    """Return the job's earliest revision with exactly this text (a repeat means no progress)."""
    statement = (
        select(ProblemRevision)
        .where(ProblemRevision.job_id == job_id, ProblemRevision.sha256 == pddl_sha256(pddl))
        .order_by(ProblemRevision.seq)
        .limit(1)
    )
    return session.scalars(statement).first()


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
            "created_at": now,
        }
        for index, diagnostic in enumerate(diagnostics)
    ]


def insert_attempt(session: Session, row: dict[str, Any]) -> Appended:
    return _insert_with_next_seq(session, _ATTEMPTS, row)


def insert_revision(session: Session, row: dict[str, Any]) -> Appended:
    return _insert_with_next_seq(session, _REVISIONS, row)


def insert_llm_call(session: Session, row: dict[str, Any]) -> str:
    session.connection().execute(insert(_LLM_CALLS), row)
    return str(row["id"])


def insert_diagnostics(session: Session, rows: list[dict[str, Any]]) -> int:
    if rows:
        session.connection().execute(insert(_DIAGNOSTICS), rows)
    return len(rows)


add_attempt = with_session(
    attempt_values, insert_attempt,
    "Append a finished attempt to the job's history, numbered next (seq 1, 2, ...).")
add_revision = with_session(
    revision_values, insert_revision,
    "Append a problem PDDL revision (seq 1, 2, ... within the job), with its parent.")
add_llm_call = with_session(
    llm_call_values, insert_llm_call,
    "Store one LLM call (a plain INSERT, like the other history rows); return its id.")
add_diagnostics = with_session(
    diagnostic_values, insert_diagnostics,
    "Store diagnostics in the order given, in one INSERT of many rows; return how many.")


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


def insert_history(session: Session, rows: HistoryRows) -> Appended:
    """Insert ``rows`` statement by statement, parents first; return the attempt as appended."""
    if rows.revision is not None:
        insert_revision(session, rows.revision)
    appended = insert_attempt(session, rows.attempt)
    for call in rows.llm_calls:
        insert_llm_call(session, call)
    insert_diagnostics(session, list(rows.diagnostics))
    return appended
