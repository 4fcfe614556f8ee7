"""A second reading beside every model extraction: ``attempts.corroboration``, ``jobs.corroborated``.

Revision ID: 0008
Revises: 0007
Create Date: 2026-12-24 22:00:00

An attempt keeps how a model's extraction compared with the offline reader's (the facts only in
one of them, whether the plan holds on the reader's problem); a succeeded job says whether its
plan was corroborated. Rows written before have neither (NULL: no second reading ran).
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0008"
down_revision: str | Sequence[str] | None = "0007"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("attempts", schema=None) as batch_op:
        batch_op.add_column(sa.Column("corroboration", sa.JSON(none_as_null=True), nullable=True))
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.add_column(sa.Column("corroborated", sa.Boolean(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.drop_column("corroborated")
    with op.batch_alter_table("attempts", schema=None) as batch_op:
        batch_op.drop_column("corroboration")
