"""Registered domains keep their versions, and jobs the version they were planned with.

Revision ID: 0010
Revises: 0009
Create Date: 2026-12-25 02:00:00

``PUT /v1/domains/{id}`` replaces a domain's glossary and/or PDDL as a new version (issue 26,
item 2). ``domain_versions`` holds every version's texts (version 1 is the registration);
``domains.version`` is the newest one's number, and ``domains.pddl``/``yaml`` stay its texts.
``jobs.domain_version`` and ``jobs.domain_version_id`` say which version a job was planned
with, so that a slow round, a replan or an export of an old job uses that one.

Rows written before: each domain becomes version 1 of itself (its texts copied); jobs keep NULL
(built-in domains have no version, and a job from before cannot say which texts it ran with:
it runs on the newest, as it did). Downgrading keeps each domain's newest texts and drops the
older versions.
"""

from __future__ import annotations

from collections.abc import Sequence
from uuid import uuid4

import sqlalchemy as sa
from alembic import op

revision: str = "0010"
down_revision: str | Sequence[str] | None = "0009"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

_domains = sa.table(
    "domains", sa.column("row_id", sa.String()), sa.column("title", sa.String()),
    sa.column("pddl", sa.Text()), sa.column("yaml", sa.Text()),
    sa.column("created_at", sa.DateTime(timezone=True)), sa.column("created_by", sa.String()))


def upgrade() -> None:
    versions = op.create_table(
        "domain_versions",
        sa.Column("id", sa.String(length=32), nullable=False),
        sa.Column("domain_row_id", sa.String(length=32), nullable=False),
        sa.Column("version", sa.Integer(), nullable=False),
        sa.Column("title", sa.String(length=200), nullable=False),
        sa.Column("pddl", sa.Text(), nullable=False),
        sa.Column("yaml", sa.Text(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("created_by", sa.String(length=128), nullable=True),
        sa.CheckConstraint("version >= 1", name=op.f("ck_domain_versions_version")),
        sa.ForeignKeyConstraint(["domain_row_id"], ["domains.row_id"], ondelete="CASCADE",
                                name=op.f("fk_domain_versions_domain_row_id_domains")),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_domain_versions")),
        sa.UniqueConstraint("domain_row_id", "version",
                            name=op.f("uq_domain_versions_domain_row_id_version")),
    )
    with op.batch_alter_table("domains", schema=None) as batch_op:
        batch_op.add_column(sa.Column("version", sa.Integer(), server_default="1",
                                      nullable=False))
    bind = op.get_bind()
    rows = bind.execute(sa.select(_domains)).mappings().all()
    # Ids made in Python, as the app makes them: no database has one UUID function for both.
    if rows:
        bind.execute(versions.insert(), [
            {"id": uuid4().hex, "domain_row_id": row["row_id"], "version": 1,
             "title": row["title"], "pddl": row["pddl"], "yaml": row["yaml"],
             "created_at": row["created_at"], "created_by": row["created_by"]}
            for row in rows])
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.add_column(sa.Column("domain_version", sa.Integer(), nullable=True))
        batch_op.add_column(sa.Column("domain_version_id", sa.String(length=32), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("jobs", schema=None) as batch_op:
        batch_op.drop_column("domain_version_id")
        batch_op.drop_column("domain_version")
    with op.batch_alter_table("domains", schema=None) as batch_op:
        batch_op.drop_column("version")
    op.drop_table("domain_versions")
