"""Jobs say why no repair ran: ``jobs.repair_skipped``.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-15 10:00:00

A job that failed with no repair to run keeps its attempt's failure reason and message, and
this column says why no repair ran. Rows written before stay NULL: they said it in their
``slow_model_required`` failure message.
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0003"
down_revision: str | Sequence[str] | None = "0002"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.add_column(sa.Column("repair_skipped", sa.Text(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.drop_column("repair_skipped")
