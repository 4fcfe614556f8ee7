"""Domains registered through the API (the built-ins live in ``domains/``).

Ids are per tenant: unique within a tenant and among shared domains, never across them, so
nothing a tenant registers or is refused tells it of another tenant's private domain. A
tenant that sees two of one id (its own private one and a shared one) gets its own.
"""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import ColumnElement, and_, or_, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db.errors import DomainExistsError, DomainNotOwnedError
from app.db.models import Domain
from app.db.repo.function import repo_function
from app.db.types import utcnow


def _visible_to(tenant: str) -> ColumnElement[bool]:
    return or_(Domain.tenant == tenant, Domain.tenant.is_(None))


# False sorts first on both backends: the tenant's own row before a shared one.
_OWN_FIRST = Domain.tenant.is_(None)


@repo_function
def add_domain(
    session: Session,
    *,
    domain_id: str,
    title: str,
    pddl: str,
    yaml: str,
    tenant: str | None = None,
    created_by: str | None = None,
) -> Domain:
    """Register a domain (``tenant`` None: shared with every tenant). Raise DomainExistsError
    (after rolling the session back) if the id is taken among the tenant's private domains or
    among the shared ones, or if the registrant ``created_by`` holds the id in the other kind
    (one would hide the other from it). Other tenants' private ids never clash."""
    if created_by is not None:
        other_kind = (Domain.tenant == created_by if tenant is None
                      else and_(Domain.tenant.is_(None), Domain.created_by == created_by))
        own = select(Domain.row_id).where(Domain.id == domain_id, other_kind)
        if session.execute(own).first() is not None:
            session.rollback()
            raise DomainExistsError(domain_id)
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
        session.flush()
    except IntegrityError as exc:
        session.rollback()
        raise DomainExistsError(domain_id) from exc
    return domain


@repo_function
def get_domain(session: Session, *, domain_id: str, tenant: str) -> Domain | None:
    """Return the registered domain the tenant plans with under this id: its own private one,
    else a shared one; None if it sees neither."""
    statement = (select(Domain).where(Domain.id == domain_id, _visible_to(tenant))
                 .order_by(_OWN_FIRST).limit(1))
    return session.scalars(statement).first()


@repo_function
def list_domains(session: Session, *, tenant: str) -> Sequence[Domain]:
    """Return the domains the tenant plans with, by id: a shared one its own hides is left out."""
    statement = select(Domain).where(_visible_to(tenant)).order_by(Domain.id, _OWN_FIRST)
    seen: dict[str, Domain] = {}
    for domain in session.scalars(statement).all():
        seen.setdefault(domain.id, domain)
    return list(seen.values())


@repo_function
def delete_domain(session: Session, *, domain_id: str, tenant: str) -> bool:
    """Delete the registered domain the tenant sees under this id; False if there is none.
    Raise DomainNotOwnedError for a shared domain that another tenant registered: every
    tenant plans with it, so only its own tenant may take it away."""
    domain = get_domain.sync(session, domain_id=domain_id, tenant=tenant)
    if domain is None:
        return False
    # No recorded registrant (rows from before it was recorded): any admin, as before.
    if domain.tenant is None and domain.created_by not in (None, tenant):
        raise DomainNotOwnedError(domain_id)
    session.delete(domain)
    session.flush()
    return True
