"""Find the domain a job names, in one order for every caller: a built-in (no registered id
takes a built-in's), else the tenant's own private domain, else a shared one
(``repo.get_domain``): a shared id never shadows a tenant's private one."""

from __future__ import annotations

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db import repo
from app.planning import DomainLibrary, DomainSpec
from app.planning.domains import load_domain


async def resolve_domain(
    db: AsyncSession | async_sessionmaker[AsyncSession], library: DomainLibrary, *,
    domain_id: str, tenant: str,
) -> DomainSpec | None:
    """Return the domain spec the tenant plans with under this id (the module's order), or
    None when the tenant knows no domain of that id. ``db``: the caller's session, or a
    factory, from which a session is opened only for a registered domain (built-ins are most
    requests, and a session costs each one its set-up and close)."""
    builtin = library.get(domain_id)
    if builtin is not None:
        return builtin
    if isinstance(db, AsyncSession):
        return await _registered(db, domain_id, tenant)
    async with db() as session:
        return await _registered(session, domain_id, tenant)


async def _registered(session: AsyncSession, domain_id: str, tenant: str) -> DomainSpec | None:
    row = await repo.get_domain(session, domain_id=domain_id, tenant=tenant)
    if row is None:
        return None
    # Registered domains were validated when they were stored; parsing again is milliseconds.
    return load_domain(row.pddl, row.yaml)
