"""Find the domain a job names, in one order for every caller: a built-in's id (no registered
id takes one), else the tenant's own private domain, else a shared one (``repo.get_domain``: a
shared id never shadows a tenant's private one), else a built-in's alias: an alias is a
convenience, so a domain a tenant registered under that name is the one it plans with."""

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
    builtin = library.by_id(domain_id)
    if builtin is not None:
        return builtin
    if isinstance(db, AsyncSession):
        registered = await _registered(db, domain_id, tenant)
    else:
        async with db() as session:
            registered = await _registered(session, domain_id, tenant)
    return registered if registered is not None else library.by_alias(domain_id)


async def _registered(session: AsyncSession, domain_id: str, tenant: str) -> DomainSpec | None:
    row = await repo.get_domain(session, domain_id=domain_id, tenant=tenant)
    if row is None:
        return None
    # Registered domains were validated when they were stored; parsing again is milliseconds.
    return load_domain(row.pddl, row.yaml)
