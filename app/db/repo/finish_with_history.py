"""Finish a job and append its last attempt's history in one PostgreSQL statement.

The fast path ends with the job's final UPDATE and the attempt's rows: its problem revision,
the attempt, its LLM calls and diagnostics. Statement by statement that is a round trip each,
after BEGIN and before COMMIT. PostgreSQL runs data-modifying CTEs as one statement, so here it
is one round trip. Each INSERT selects from the UPDATE's RETURNING: rows are added only when the
UPDATE matched, and the transaction then holds the job's row lock (an UPDATE locks the row it
changes), which is what history appends need (``unit_of_work.lock_job``). When the UPDATE
matches nothing (the job is final, or no longer the caller's), nothing is written and the
caller appends step by step, taking the lock itself. PostgreSQL only: ``app.pipeline.store``
is where it is chosen.

One gap remains. The statement's snapshot is taken before it waits for that lock, so a history
row that another transaction committed during the wait is missing from the ``seq`` count. The
UNIQUE(job_id, seq) constraints then refuse the insert, and ``SeqTakenError`` tells the caller to
run the write again step by step in a new transaction (the lock comes first there).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, cast

from sqlalchemy import CTE, Select, Table, bindparam, insert, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session
from sqlalchemy.sql.dml import ReturningUpdate

from app.db.errors import SeqTakenError
from app.db.models import Attempt, DiagnosticRow, Job, LlmCall, ProblemRevision
from app.db.repo.history import next_seq
from app.db.repo.history_rows import HistoryRows
from app.db.repo.job_finish import Finish, finished_job

_REVISIONS = cast(Table, ProblemRevision.__table__)
_ATTEMPTS = cast(Table, Attempt.__table__)
_LLM_CALLS = cast(Table, LlmCall.__table__)
_DIAGNOSTICS = cast(Table, DiagnosticRow.__table__)

MAX_LLM_CALLS = 4
MAX_DIAGNOSTICS = 16
"""Larger attempts are written step by step: each count is a statement shape of its own, and
the shapes are built once and kept."""

_SEQ_CONSTRAINTS = frozenset({"uq_attempts_job_id_seq", "uq_problem_revisions_job_id_seq"})


@dataclass(frozen=True)
class _Shape:
    """What the statement's text depends on: the finish's UPDATE and each row's columns."""

    finish: ReturningUpdate[Any]
    revision: tuple[str, ...] | None
    attempt: tuple[str, ...]
    llm_calls: tuple[tuple[str, ...], ...]
    diagnostics: tuple[tuple[str, ...], ...]


def fits(rows: HistoryRows) -> bool:
    """Whether ``finish_with_history`` can write these rows (on PostgreSQL): not too many."""
    return len(rows.llm_calls) <= MAX_LLM_CALLS and len(rows.diagnostics) <= MAX_DIAGNOSTICS


def finish_with_history(session: Session, finish: Finish, rows: HistoryRows) -> Job | None:
    """Run ``finish`` and insert ``rows`` in one statement; return the finished job, or None
    (nothing written) when the UPDATE matched nothing. Raise SeqTakenError when a concurrent
    append took the attempt's or revision's ``seq``: this transaction is then spoilt."""
    shape = _Shape(
        finish.statement,
        None if rows.revision is None else tuple(rows.revision),
        tuple(rows.attempt),
        tuple(tuple(call) for call in rows.llm_calls),
        tuple(tuple(diagnostic) for diagnostic in rows.diagnostics),
    )
    parameters = dict(finish.parameters)
    for prefix, values in _prefixed(rows):
        parameters.update({prefix + key: value for key, value in values.items()})
    try:
        job = session.connection().execute(_statement(shape), parameters).one_or_none()
    except IntegrityError as exc:
        if _constraint(exc) in _SEQ_CONSTRAINTS:
            raise SeqTakenError(finish.job_id) from exc
        raise
    return finished_job(session, finish, job)


def _prefixed(rows: HistoryRows) -> list[tuple[str, dict[str, Any]]]:
    """Each row with the prefix of its parameters' names (they share one statement)."""
    named = [] if rows.revision is None else [("rv_", rows.revision)]
    named.append(("at_", rows.attempt))
    named += [(f"lc{index}_", call) for index, call in enumerate(rows.llm_calls)]
    named += [(f"dg{index}_", row) for index, row in enumerate(rows.diagnostics)]
    return named


@functools.lru_cache(maxsize=64)
def _statement(shape: _Shape) -> Select[Any]:
    finished = shape.finish.cte("finished")
    inserts = [] if shape.revision is None else [
        _insert(_REVISIONS, "rv_", shape.revision, finished, numbered=True)]
    inserts.append(_insert(_ATTEMPTS, "at_", shape.attempt, finished, numbered=True))
    inserts += [_insert(_LLM_CALLS, f"lc{index}_", columns, finished, numbered=False)
                for index, columns in enumerate(shape.llm_calls)]
    inserts += [_insert(_DIAGNOSTICS, f"dg{index}_", columns, finished, numbered=False)
                for index, columns in enumerate(shape.diagnostics)]
    return select(finished).add_cte(*inserts)


def _insert(table: Table, prefix: str, columns: tuple[str, ...], finished: CTE, *,
            numbered: bool) -> CTE:
    """INSERT INTO table SELECT <parameters> FROM finished: a row only if the job was updated.
    A numbered table's ``seq`` is the job's next (``next_seq``)."""
    values: list[Any] = [bindparam(prefix + name, type_=table.c[name].type) for name in columns]
    names = list(columns)
    if numbered:
        names.append("seq")
        values.append(next_seq(table, bindparam(prefix + "job_id", type_=table.c.job_id.type)))
    source = select(*values).select_from(finished)
    return insert(table).from_select(names, source).cte(prefix + "insert")


def _constraint(exc: IntegrityError) -> str | None:
    """The violated constraint's name, as the driver (asyncpg) reports it."""
    for error in (exc.orig, getattr(exc.orig, "__cause__", None)):
        name = getattr(error, "constraint_name", None)
        if isinstance(name, str):
            return name
    return None
