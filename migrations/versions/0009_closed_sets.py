"""Closed sets at the storage edge: CHECK constraints on failure reasons, attempt kinds, extractors.

Revision ID: 0009
Revises: 0008
Create Date: 2026-12-25 00:00:00

``jobs.failure_reason``, ``attempts.failure_reason``, ``attempts.kind`` and ``attempts.extractor``
held any string; the code has always written the values of ``FailureReason``, ``RoundKind`` and
``Extractor`` (issue 30, item 3). Each column now takes only those values (or NULL where it is
nullable), as ``jobs.status`` and ``attempts.system`` already did. No value outside the sets
was ever written by the service, so none is mapped: a database holding one (written by hand,
or by a tool) refuses the upgrade, naming the column, each value and its row count, and is left
as it was. On SQLite, adding a CHECK rebuilds the table (batch mode, foreign keys off in
``app.db.migrate``); the constraints already there are reflected by name and kept.

The sets are written out here, not imported: this revision must mean the same after the enums
grow (a new value comes with a migration of its own, and tests/db/test_closed_sets.py fails
until it does).
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0009"
down_revision: str | Sequence[str] | None = "0008"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

FAILURE_REASONS = (
    "extraction_error", "llm_timeout", "invalid_extraction", "ungrounded_extraction",
    "goal_already_true", "copied_example", "readings_disagree", "unsolvable", "planner_timeout",
    "planner_memout", "planner_error", "invalid_plan", "cancelled", "slow_model_required",
    "no_progress", "rounds_exhausted", "slow_llm_error", "internal_error", "unknown_domain",
)
ROUND_KINDS = ("fast", "replan", "deterministic_repair", "llm_repair", "execution_replan")
EXTRACTORS = ("rules", "llm", "oracle", "observation", "stored", "repair")

# (table, column, values, nullable): the constraint is named after the column, as ck_jobs_status.
CLOSED = (
    ("jobs", "failure_reason", FAILURE_REASONS, True),
    ("attempts", "kind", ROUND_KINDS, False),
    ("attempts", "extractor", EXTRACTORS, True),
    ("attempts", "failure_reason", FAILURE_REASONS, True),
)


def check_sql(column: str, values: Sequence[str], nullable: bool) -> str:
    """The CHECK's condition, spelt as ``app.db.enums.check_in`` spells it for the models."""
    allowed = f"{column} IN ({', '.join(repr(value) for value in values)})"
    return f"{column} IS NULL OR {allowed}" if nullable else allowed


def outside_rows() -> list[str]:
    """Each stored value outside its column's set, with its row count, in words."""
    bind = op.get_bind()
    found = []
    for table_name, column_name, values, _ in CLOSED:
        column = sa.column(column_name, sa.String())
        table = sa.table(table_name, column)
        rows = bind.execute(
            sa.select(column, sa.func.count()).select_from(table)
            .where(column.is_not(None), column.not_in(values))
            .group_by(column).order_by(column)).all()
        found += [f"{table_name}.{column_name} = {value!r} in {count} row(s)"
                  for value, count in rows]
    return found


def upgrade() -> None:
    if outside := outside_rows():
        raise RuntimeError(
            "cannot upgrade to 0009: values outside the closed sets of failure reasons, attempt "
            f"kinds and extractors are stored: {'; '.join(outside)}. Correct or delete those "
            "rows, then migrate again (nothing was changed)")
    for table_name in ("jobs", "attempts"):
        with op.batch_alter_table(table_name, schema=None) as batch_op:
            for table, column, values, nullable in CLOSED:
                if table == table_name:
                    batch_op.create_check_constraint(
                        op.f(f"ck_{table}_{column}"), check_sql(column, values, nullable))


def downgrade() -> None:
    for table_name in ("attempts", "jobs"):
        with op.batch_alter_table(table_name, schema=None) as batch_op:
            for table, column, _, _ in CLOSED:
                if table == table_name:
                    batch_op.drop_constraint(op.f(f"ck_{table}_{column}"), type_="check")
