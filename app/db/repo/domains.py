"""Domains registered through the API (the built-ins live in ``domains/``)."""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import ColumnElement, or_, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import AsyncSession

from app.db.errors import DomainExistsError, DomainNotOwnedError
from app.db.models import Domain
from app.db.types import utcnow


def _visible_to(tenant: str) -> ColumnElement[bool]:
    return or_(Domain.tenant == tenant, Domain.tenant.is_(None))


async def add_domain(
    session: AsyncSession,
    *,
    domain_id: str,
    title: str,
    pddl: str,
    yaml: str,
    tenant: str | None = None,
    created_by: str | None = None,
) -> Domain:
    """Register a domain (``tenant`` None: visible to all). Raise DomainExistsError (after
    rolling the session back) if the id is taken."""
    domain = Domain(
        id=domain_id,
        tenant=tenant,
        title=title,
        pddl=pddl,
        yaml=yaml,
        created_by=created_by,
        created_at=utcnow(),
    )
    session.add(domain)
    try:
        await session.flush()
    except IntegrityError as exc:
        await session.rollback()
        raise DomainExistsError(domain_id) from exc
    return domain


async def get_domain(session: AsyncSession, *, domain_id: str, tenant: str) -> Domain | None:
    """Return the registered domain if the tenant may see it (its own, or a shared one)."""
    statement = select(Domain).where(Domain.id == domain_id, _visible_to(tenant))
    return (await session.scalars(statement)).first()


async def list_domains(session: AsyncSession, *, tenant: str) -> Sequence[Domain]:
    statement = select(Domain).where(_visible_to(tenant)).order_by(Domain.id)
    return (await session.scalars(statement)).all()


async def delete_domain(session: AsyncSession, *, domain_id: str, tenant: str) -> bool:
    """Delete the registered domain the tenant sees under this id; False if there is none.
    Raise DomainNotOwnedError for a shared domain that another tenant registered: every
    tenant plans with it, so only its own tenant may take it away."""
    domain = await get_domain(session, domain_id=domain_id, tenant=tenant)
    if domain is None:
        return False
    # No recorded registrant (rows from before it was recorded): any admin, as before.
    if domain.tenant is None and domain.created_by not in (None, tenant):
        raise DomainNotOwnedError(domain_id)
    await session.delete(domain)
    await session.flush()
    return True
