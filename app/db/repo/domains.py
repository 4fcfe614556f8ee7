"""Domains registered through the API (the built-ins live in ``domains/``).

Ids are per tenant: unique within a tenant and among shared domains, never across them, so
nothing a tenant registers or is refused tells it of another tenant's private domain. A
tenant that sees two of one id (its own private one and a shared one) gets its own.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from sqlalchemy import ColumnElement, and_, or_, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.db.errors import DomainExistsError, DomainNotOwnedError, DomainVersionConflictError
from app.db.models import Domain, DomainVersion, new_id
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
    now = utcnow()
    domain = Domain(row_id=new_id(), id=domain_id, tenant=tenant, title=title, pddl=pddl,
                    yaml=yaml, version=1, created_by=created_by, created_at=now)
    session.add(domain)
    try:
        session.flush()
    except IntegrityError as exc:
        session.rollback()
        raise DomainExistsError(domain_id) from exc
    session.add(DomainVersion(domain_row_id=domain.row_id, version=1, title=title, pddl=pddl,
                              yaml=yaml, created_by=created_by, created_at=now))
    session.flush()
    return domain


@repo_function
def get_domain(session: Session, *, domain_id: str, tenant: str) -> Domain | None:
    """Return the registered domain the tenant plans with under this id: its own private one,
    else a shared one; None if it sees neither."""
    statement = (select(Domain).where(Domain.id == domain_id, _visible_to(tenant))
                 .order_by(_OWN_FIRST).limit(1))
    return session.scalars(statement).first()


@dataclass(frozen=True)
class DomainTexts:
    """One version of a registered domain: its texts, number and ``domain_versions`` id."""

    domain_id: str
    title: str
    pddl: str
    yaml: str
    version: int
    version_id: str | None
    """None only for a domain row written without its version row (by hand)."""


def _texts(domain: Domain, version: DomainVersion | None) -> DomainTexts:
    if version is None:
        return DomainTexts(domain.id, domain.title, domain.pddl, domain.yaml, domain.version, None)
    return DomainTexts(domain.id, version.title, version.pddl, version.yaml, version.version,
                       version.id)


@repo_function
def get_domain_texts(session: Session, *, domain_id: str, tenant: str,
                     version: int | None = None) -> DomainTexts | None:
    """Return the texts of the registered domain the tenant plans with under this id (as
    ``get_domain`` finds it): its newest version, or version ``version``; None if the tenant
    sees no such domain or it has no such version."""
    domain = get_domain.sync(session, domain_id=domain_id, tenant=tenant)
    if domain is None:
        return None
    wanted = domain.version if version is None else version
    row = session.scalars(select(DomainVersion).where(
        DomainVersion.domain_row_id == domain.row_id, DomainVersion.version == wanted)).first()
    if row is None and wanted != domain.version:
        return None
    return _texts(domain, row)


@repo_function
def get_domain_version(session: Session, *, version_id: str) -> DomainVersion | None:
    """Return the stored version with this id (a job's ``domain_version_id``); None once its
    domain was deleted."""
    return session.get(DomainVersion, version_id)


@repo_function
def add_domain_version(
    session: Session,
    *,
    domain_id: str,
    tenant: str,
    title: str,
    pddl: str,
    yaml: str,
    expected_version: int | None = None,
    created_by: str | None = None,
) -> DomainTexts | None:
    """Make the texts the newest version of the registered domain the tenant sees under this
    id (``get_domain``'s order); None if it sees none. Raise DomainNotOwnedError for a shared
    domain another tenant registered, and DomainVersionConflictError (after rolling the session
    back) when the newest version is not ``expected_version`` (None: any) or a concurrent update
    took the next number first."""
    domain = get_domain.sync(session, domain_id=domain_id, tenant=tenant)
    if domain is None:
        return None
    if domain.tenant is None and domain.created_by not in (None, tenant):
        raise DomainNotOwnedError(domain_id, "change")
    current = domain.version
    if expected_version is not None and current != expected_version:
        session.rollback()
        raise DomainVersionConflictError(
            domain_id, f"is at version {current}, not {expected_version} (If-Match)")
    # Conditional on the number read: of two concurrent updates, one moves it, the other fails.
    moved = session.execute(
        update(Domain).where(Domain.row_id == domain.row_id, Domain.version == current)
        .values(version=current + 1, title=title, pddl=pddl, yaml=yaml)
        .returning(Domain.row_id).execution_options(synchronize_session=False)).first()
    row = DomainVersion(domain_row_id=domain.row_id, version=current + 1, title=title, pddl=pddl,
                        yaml=yaml, created_by=created_by, created_at=utcnow())
    if moved is not None:
        session.add(row)
        try:
            session.flush()
        except IntegrityError:
            moved = None
    if moved is None:
        session.rollback()
        raise DomainVersionConflictError(
            domain_id, f"was updated by another request while this one made version {current + 1}")
    return DomainTexts(domain_id, title, pddl, yaml, row.version, row.id)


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
