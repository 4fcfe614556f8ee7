"""Diagnostics keep their suggestions: ``diagnostics.suggest``.

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-17 15:00:00

A Level-3 root cause (``missing_initial_facts``, an empty invariant group) suggests initial facts
whose addition would make the goal reachable. They were kept only in the message text; the column
holds them as a list of PDDL facts for the attempts' JSON and the repair prompt. Rows written
before have none (NULL).
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0006"
down_revision: str | Sequence[str] | None = "0005"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("diagnostics", schema=None) as batch_op:
        batch_op.add_column(sa.Column("suggest", sa.JSON(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("diagnostics", schema=None) as batch_op:
        batch_op.drop_column("suggest")
