"""Find the domain a job names, in one order for every caller: a built-in's id (no registered
id takes one), else the tenant's own private domain, else a shared one (``repo.get_domain``: a
shared id never shadows a tenant's private one), else a built-in's alias: an alias is a
convenience, so a domain a tenant registered under that name is the one it plans with.

A registered domain has versions (``PUT /v1/domains/{id}`` adds one); a new job is planned with
the newest (``resolve_domain_version``, which says which one), and everything later done for the
job (a slow round, a replan, an export) with the version it recorded (``resolve_job_domain``)."""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db import repo
from app.db.models import Job
from app.planning import DomainLibrary, DomainSpec
from app.planning.domains import load_domain


@dataclass(frozen=True)
class ResolvedDomain:
    """A domain's spec and, for a registered one, the version it was read from."""

    spec: DomainSpec
    version: int | None = None
    """None for a built-in."""
    version_id: str | None = None


async def resolve_domain_version(
    db: AsyncSession | async_sessionmaker[AsyncSession], library: DomainLibrary, *,
    domain_id: str, tenant: str, version: int | None = None,
) -> ResolvedDomain | None:
    """Return the domain the tenant plans with under this id (the module's order): a
    registered one at its newest version, or at ``version``; None when the tenant knows no
    such domain (or version). ``db``: the caller's session, or a factory, from which a session
    is opened only for a registered domain (built-ins are most requests, and a session costs
    each one its set-up and close)."""
    builtin = library.by_id(domain_id)
    if builtin is not None:
        return ResolvedDomain(builtin) if version is None else None
    if isinstance(db, AsyncSession):
        registered = await _registered(db, domain_id, tenant, version)
    else:
        async with db() as session:
            registered = await _registered(session, domain_id, tenant, version)
    if registered is not None or version is not None:
        return registered
    aliased = library.by_alias(domain_id)
    return None if aliased is None else ResolvedDomain(aliased)


async def resolve_domain(
    db: AsyncSession | async_sessionmaker[AsyncSession], library: DomainLibrary, *,
    domain_id: str, tenant: str,
) -> DomainSpec | None:
    """Return the spec of ``resolve_domain_version``'s domain (a registered one's newest)."""
    found = await resolve_domain_version(db, library, domain_id=domain_id, tenant=tenant)
    return None if found is None else found.spec


async def resolve_job_domain(session: AsyncSession, library: DomainLibrary, job: Job
                             ) -> DomainSpec | None:
    """Return the domain spec the job was planned with: the version it recorded; the
    newest for a job that recorded none (a built-in's, or one from before versions were
    kept); None when that version (or the domain) is gone."""
    if job.domain_version_id is None:
        return await resolve_domain(session, library, domain_id=job.domain_id,
                                    tenant=job.tenant)
    row = await repo.get_domain_version(session, version_id=job.domain_version_id)
    # Stored versions were validated when they were stored; parsing again is milliseconds.
    return None if row is None else load_domain(row.pddl, row.yaml)


async def _registered(session: AsyncSession, domain_id: str, tenant: str, version: int | None
                      ) -> ResolvedDomain | None:
    texts = await repo.get_domain_texts(session, domain_id=domain_id, tenant=tenant,
                                        version=version)
    if texts is None:
        return None
    # Registered domains were validated when they were stored; parsing again is milliseconds.
    return ResolvedDomain(load_domain(texts.pddl, texts.yaml), texts.version, texts.version_id)
