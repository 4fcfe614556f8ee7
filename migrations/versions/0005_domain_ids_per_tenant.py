"""Registered domain ids are per tenant: ``domains.row_id`` becomes the key.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-17 12:00:00

The domain id was the primary key, one namespace over every tenant: a tenant learnt from a 409
that another tenant's private id existed, and could take an id from everyone by sharing it
first. Now an id is unique within its tenant (``uq_domains_tenant_id``) and among shared
domains (``uq_domains_shared_id``, a partial index, as a UNIQUE constraint takes NULL tenants
for distinct); each row has a key of its own. Rows written before keep their ids and get a
fresh ``row_id``. Downgrading refuses while an id is registered more than once.
"""

from __future__ import annotations

from collections.abc import Sequence
from uuid import uuid4

import sqlalchemy as sa
from alembic import op

revision: str = "0005"
down_revision: str | Sequence[str] | None = "0004"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

SHARED = sa.text("tenant IS NULL")
_domains = sa.table("domains", sa.column("id", sa.String()), sa.column("row_id", sa.String()))


def upgrade() -> None:
    with op.batch_alter_table("domains", schema=None) as batch_op:
        batch_op.add_column(sa.Column("row_id", sa.String(length=32), nullable=True))
    bind = op.get_bind()
    # Ids are still unique here: each row is found by its id. Made in Python, as the app does.
    for (domain_id,) in bind.execute(sa.select(_domains.c.id)).all():
        bind.execute(_domains.update().where(_domains.c.id == domain_id)
                     .values(row_id=uuid4().hex))
    with op.batch_alter_table("domains", schema=None) as batch_op:
        batch_op.alter_column("row_id", existing_type=sa.String(length=32), nullable=False)
        batch_op.drop_constraint("pk_domains", type_="primary")
        batch_op.create_primary_key("pk_domains", ["row_id"])
        batch_op.drop_index("ix_domains_tenant")
        batch_op.create_unique_constraint("uq_domains_tenant_id", ["tenant", "id"])
        batch_op.create_index("uq_domains_shared_id", ["id"], unique=True,
                              sqlite_where=SHARED, postgresql_where=SHARED)


def downgrade() -> None:
    repeated = op.get_bind().execute(
        sa.select(_domains.c.id).group_by(_domains.c.id).having(sa.func.count() > 1)
        .order_by(_domains.c.id)).scalars().all()
    if repeated:
        ids = ", ".join(repr(domain_id) for domain_id in repeated)
        raise RuntimeError(f"cannot downgrade below 0005: the domain ids {ids} are registered "
                           "by more than one tenant; delete all but one of each first")
    with op.batch_alter_table("domains", schema=None) as batch_op:
        batch_op.drop_index("uq_domains_shared_id")
        batch_op.drop_constraint("uq_domains_tenant_id", type_="unique")
        batch_op.drop_constraint("pk_domains", type_="primary")
        batch_op.create_primary_key("pk_domains", ["id"])
        batch_op.create_index("ix_domains_tenant", ["tenant"], unique=False)
        batch_op.drop_column("row_id")
