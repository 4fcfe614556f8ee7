"""Background plan improvement: the ``plan_improvement`` attempt kind and the job's plan quality.

Revision ID: 0011
Revises: 0010
Create Date: 2026-12-25 02:30:00

A succeeded job keeps searching for a cheaper plan (issue 29). Each search is an attempt of kind
``plan_improvement``, so ``ck_attempts_kind`` takes that value too. The job gains
``plan_lower_bound`` (no plan costs less), ``plan_optimal`` (proven), ``plan_revision`` (1 for
the first plan, one more per replacement), ``improvement`` (the background search's state) and
``proposed_plan`` (a cheaper plan offered once execution has started). Rows written before keep
their plan as revision 1, unproven, with no improvement.

The set is written out, as in 0009: this revision must mean the same after the enum grows.
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0011"
down_revision: str | Sequence[str] | None = "0010"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

BEFORE = ("fast", "replan", "deterministic_repair", "llm_repair", "execution_replan")
ROUND_KINDS = (*BEFORE, "plan_improvement")


def _kinds(values: Sequence[str]) -> str:
    return f"kind IN ({', '.join(repr(value) for value in values)})"


def upgrade() -> None:
    with op.batch_alter_table("attempts", schema=None) as batch_op:
        batch_op.drop_constraint(op.f("ck_attempts_kind"), type_="check")
        batch_op.create_check_constraint(op.f("ck_attempts_kind"), _kinds(ROUND_KINDS))
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.add_column(sa.Column("plan_lower_bound", sa.Float(), nullable=True))
        batch_op.add_column(sa.Column("plan_optimal", sa.Boolean(), nullable=False,
                                      server_default=sa.false()))
        batch_op.add_column(sa.Column("plan_revision", sa.Integer(), nullable=False,
                                      server_default="1"))
        batch_op.add_column(sa.Column("improvement", sa.JSON(none_as_null=True), nullable=True))
        batch_op.add_column(sa.Column("proposed_plan", sa.JSON(none_as_null=True), nullable=True))
        batch_op.create_check_constraint(op.f("ck_jobs_plan_revision"), "plan_revision >= 1")


def downgrade() -> None:
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.drop_constraint(op.f("ck_jobs_plan_revision"), type_="check")
        for column in ("proposed_plan", "improvement", "plan_revision", "plan_optimal",
                       "plan_lower_bound"):
            batch_op.drop_column(column)
    # Improvement attempts have no kind before this revision: they go with it.
    op.execute("DELETE FROM attempts WHERE kind = 'plan_improvement'")
    with op.batch_alter_table("attempts", schema=None) as batch_op:
        batch_op.drop_constraint(op.f("ck_attempts_kind"), type_="check")
        batch_op.create_check_constraint(op.f("ck_attempts_kind"), _kinds(BEFORE))
