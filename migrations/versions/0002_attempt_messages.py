"""Attempts keep their failure message and their plan in plain words in columns of their own.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-14 01:05:00

Before, both were tucked into the ``timings`` JSON; rows written that way are moved over.
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0002"
down_revision: str | Sequence[str] | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

_attempts = sa.table(
    "attempts",
    sa.column("id", sa.String()),
    sa.column("timings", sa.JSON()),
    sa.column("failure_message", sa.Text()),
    sa.column("plan_words", sa.JSON()),
)


def upgrade() -> None:
    with op.batch_alter_table("attempts", schema=None) as batch_op:
        batch_op.add_column(sa.Column("failure_message", sa.Text(), nullable=True))
        batch_op.add_column(sa.Column("plan_words", sa.JSON(), nullable=True))
    connection = op.get_bind()
    rows = connection.execute(sa.select(_attempts.c.id, _attempts.c.timings)).all()
    for row_id, timings in rows:
        if not isinstance(timings, dict) or not (
            "failure_message" in timings or "plan_words" in timings
        ):
            continue
        rest = {k: v for k, v in timings.items() if k not in ("failure_message", "plan_words")}
        connection.execute(
            sa.update(_attempts)
            .where(_attempts.c.id == row_id)
            .values(failure_message=timings.get("failure_message") or None,
                    plan_words=timings.get("plan_words") or None, timings=rest)
        )


def downgrade() -> None:
    with op.batch_alter_table("attempts", schema=None) as batch_op:
        batch_op.drop_column("plan_words")
        batch_op.drop_column("failure_message")
