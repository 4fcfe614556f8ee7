"""Jobs keep the last execution report a client sent: ``jobs.progress``.

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-17 15:00:00

``POST /v1/jobs/{id}/progress`` records the step a robot reached (step, status, time, whether
it started a replan, and the report's fingerprint that makes a repeated report a no-op). Rows
written before have none (NULL).
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0007"
down_revision: str | Sequence[str] | None = "0006"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.add_column(sa.Column("progress", sa.JSON(none_as_null=True), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.drop_column("progress")
