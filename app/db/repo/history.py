"""A job's append-only history: attempts, problem revisions, LLM calls, diagnostics and
webhook deliveries. Rows are inserted (built by ``history_rows``), never updated.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

from sqlalchemy import BindParameter, ScalarSelect, Table, bindparam, func, insert, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session, selectinload
from sqlalchemy.sql.dml import ReturningInsert

from app.db.enums import AttemptOutcome
from app.db.errors import JobNotFoundError
from app.db.models import (
    Attempt,
    DiagnosticRow,
    Job,
    LlmCall,
    ProblemRevision,
    WebhookDelivery,
)
from app.db.repo.function import repo_function, row_writer
from app.db.repo.history_rows import (
    HistoryRows,
    attempt_values,
    diagnostic_values,
    llm_call_values,
    pddl_sha256,
    revision_values,
    webhook_delivery_values,
)
from app.db.unit_of_work import lock_job

_ATTEMPTS = cast(Table, Attempt.__table__)
_REVISIONS = cast(Table, ProblemRevision.__table__)
_LLM_CALLS = cast(Table, LlmCall.__table__)
_DIAGNOSTICS = cast(Table, DiagnosticRow.__table__)
_DELIVERIES = cast(Table, WebhookDelivery.__table__)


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
    is locked first, once a transaction (``unit_of_work.lock_job``); SQLite has no row locks
    and needs no round trip for one. The UNIQUE(job_id, seq) constraint is the last guard
    either way.
    """
    job_id = values["job_id"]
    lock_job(session, job_id)
    try:
        parameters = {"seq_job_id": job_id, **values}
        row = session.connection().execute(_next_seq_insert(table), parameters).one()
        return Appended(str(row.id), int(row.seq))
    except IntegrityError as exc:
        if session.get(Job, job_id) is None:
            raise JobNotFoundError(job_id) from exc
        raise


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


add_attempt = row_writer(
    attempt_values, insert_attempt,
    doc="Append a finished attempt to the job's history, numbered next (seq 1, 2, ...).")
add_revision = row_writer(
    revision_values, insert_revision,
    doc="Append a problem PDDL revision (seq 1, 2, ... within the job), with its parent.")
add_llm_call = row_writer(
    llm_call_values, insert_llm_call,
    doc="Store one LLM call (a plain INSERT, like the other history rows); return its id.")
add_diagnostics = row_writer(
    diagnostic_values, insert_diagnostics,
    doc="Store diagnostics in the order given, in one INSERT of many rows; return how many.")


def insert_history(session: Session, rows: HistoryRows) -> Appended:
    """Insert ``rows`` statement by statement, parents first; return the attempt as appended."""
    if rows.revision is not None:
        insert_revision(session, rows.revision)
    appended = insert_attempt(session, rows.attempt)
    for call in rows.llm_calls:
        insert_llm_call(session, call)
    insert_diagnostics(session, list(rows.diagnostics))
    return appended


def insert_webhook_delivery(session: Session, row: dict[str, Any]) -> str:
    session.connection().execute(insert(_DELIVERIES), row)
    return str(row["id"])


add_webhook_delivery = row_writer(
    webhook_delivery_values, insert_webhook_delivery,
    doc="Store one webhook delivery attempt (a plain INSERT); return its id.")


@repo_function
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


@repo_function
def list_revisions(session: Session, *, job_id: str) -> Sequence[ProblemRevision]:
    statement = (
        select(ProblemRevision)
        .where(ProblemRevision.job_id == job_id)
        .order_by(ProblemRevision.seq)
    )
    return session.scalars(statement).all()


@repo_function
def list_attempts(session: Session, job_id: str) -> Sequence[Attempt]:
    """Return the job's attempts in order, each with its LLM calls, diagnostics and revision
    loaded (the relationships refuse lazy loading: async code cannot do it)."""
    statement = (
        select(Attempt)
        .where(Attempt.job_id == job_id)
        .order_by(Attempt.seq)
        .options(
            selectinload(Attempt.llm_calls),
            selectinload(Attempt.diagnostics),
            selectinload(Attempt.revision),
        )
    )
    return session.scalars(statement).all()


@repo_function
def list_plan_attempts(session: Session, *, job_id: str, plan: Sequence[str],
                       with_revisions: bool = False) -> list[Attempt]:
    """Return the succeeded attempts that found ``plan``, newest first, without their LLM calls
    or diagnostics, and their revisions only ``with_revisions``: a progress report reads them
    for each step a robot takes, and a repaired job's calls hold every prompt of every round
    (the revisions' query is 2 of 4.8 ms: perf/plan_read.py, perf/RESULTS.md)."""
    statement = (
        select(Attempt)
        .where(Attempt.job_id == job_id, Attempt.outcome == AttemptOutcome.SUCCEEDED)
        .order_by(Attempt.seq.desc())
    )
    if with_revisions:
        statement = statement.options(selectinload(Attempt.revision))
    wanted = list(plan)  # the plan column is JSON: compared here, alike on every backend
    return [a for a in session.scalars(statement) if a.plan == wanted]


@repo_function
def count_attempts(session: Session, *, job_id: str) -> int:
    statement = select(func.count()).select_from(Attempt).where(Attempt.job_id == job_id)
    return int(session.execute(statement).scalar_one())


@repo_function
def list_job_diagnostics(session: Session, *, job_id: str) -> Sequence[DiagnosticRow]:
    """Return every diagnostic of the job, attempts' and the job's own, oldest first."""
    statement = (
        select(DiagnosticRow)
        .where(DiagnosticRow.job_id == job_id)
        .order_by(DiagnosticRow.created_at, DiagnosticRow.seq)
    )
    return session.scalars(statement).all()


@repo_function
def list_webhook_deliveries(
    session: Session, *, job_id: str
) -> Sequence[WebhookDelivery]:
    statement = (
        select(WebhookDelivery)
        .where(WebhookDelivery.job_id == job_id)
        .order_by(WebhookDelivery.created_at, WebhookDelivery.attempt_no)
    )
    return session.scalars(statement).all()
