"""Jobs count the claims whose handling crashed: ``jobs.crashes``.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-17 10:00:00

Each claim of a job by the slow system adds one; a claim that ends in order (the job final, or
handed back after a transient fault or at shutdown) takes it back. What is left counts the
handlings that raised or whose worker died: at ``DUPLEX_MAX_JOB_CRASHES`` the job fails with
``internal_error`` instead of being dispatched again. Rows written before start at 0.
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004"
down_revision: str | Sequence[str] | None = "0003"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.add_column(
            sa.Column("crashes", sa.Integer(), server_default="0", nullable=False))


def downgrade() -> None:
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.drop_column("crashes")
