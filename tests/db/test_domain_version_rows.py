"""Domain versions in storage, on SQLite and PostgreSQL: migration 0010 with rows written before
it (each registered domain becomes version 1 of itself, its texts copied; jobs keep no version,
NULL: they run on the newest, as before; a downgrade keeps each domain's newest texts), and two
updates at once."""

from __future__ import annotations

import asyncio
from datetime import UTC, datetime
from typing import Any

import pytest
from sqlalchemy.exc import IntegrityError
from support.db import run_sql

from app.db import repo
from app.db.errors import DomainVersionConflictError
from app.db.migrate import downgrade_to, upgrade_to_head
from app.db.session import make_engine, make_sessionmaker

AT = datetime(2026, 12, 1, tzinfo=UTC)


async def _sql(url: str, *statements: tuple[str, dict[str, Any]]) -> list[Any]:
    """On the app's engine (SQLite's foreign keys on, as the service runs)."""
    return await run_sql(make_engine(url), *statements)


def _domain(row_id: str, domain_id: str, tenant: str | None) -> tuple[str, dict[str, Any]]:
    return ("INSERT INTO domains (row_id, id, tenant, title, pddl, yaml, created_at, created_by) "
            "VALUES (:row_id, :id, :tenant, :title, :pddl, :yaml, :at, :tenant)",
            {"row_id": row_id, "id": domain_id, "tenant": tenant, "title": f"T {domain_id}",
             "pddl": f"(define (domain {domain_id}))", "yaml": f"id: {domain_id}", "at": AT})


JOB = ("INSERT INTO jobs (id, tenant, domain_id, task, options, status, created_at, updated_at) "
       "VALUES ('j' || :n, 'acme', 'mine', 'a task', '{}', 'succeeded', :at, :at)")


async def test_each_domain_becomes_its_own_version_1(fresh_url: str) -> None:
    await upgrade_to_head(fresh_url)
    await downgrade_to(fresh_url, "0009")
    await _sql(fresh_url, _domain("r" * 32, "mine", "acme"), _domain("s" * 32, "shared", None),
               (JOB, {"n": "1" * 31, "at": AT}))

    await upgrade_to_head(fresh_url)
    versions = await _sql(fresh_url, (
        "SELECT v.domain_row_id, v.version, v.title, v.pddl, v.yaml, v.created_by, d.version "
        "AS current FROM domain_versions v JOIN domains d ON d.row_id = v.domain_row_id "
        "ORDER BY v.domain_row_id", {}))
    assert [tuple(v) for v in versions] == [
        ("r" * 32, 1, "T mine", "(define (domain mine))", "id: mine", "acme", 1),
        ("s" * 32, 1, "T shared", "(define (domain shared))", "id: shared", None, 1)]
    jobs = await _sql(fresh_url, ("SELECT domain_version, domain_version_id FROM jobs", {}))
    assert [tuple(j) for j in jobs] == [(None, None)]
    # One row per number of a domain, and only for a domain that exists.
    taken = ("INSERT INTO domain_versions (id, domain_row_id, version, title, pddl, yaml, "
             "created_at) VALUES (:id, :row, :version, 't', 'p', 'y', :at)")
    for row, version in (("r" * 32, 1), ("x" * 32, 1), ("r" * 32, 0)):
        with pytest.raises(IntegrityError):
            await _sql(fresh_url, (taken, {"id": "v" * 32, "row": row, "version": version,
                                           "at": AT}))

    # A second version, then down: the domain keeps its newest texts, the versions go.
    await _sql(fresh_url, (taken, {"id": "v" * 32, "row": "r" * 32, "version": 2, "at": AT}),
               ("UPDATE domains SET version = 2, pddl = 'p', yaml = 'y' WHERE row_id = :row",
                {"row": "r" * 32}))
    await downgrade_to(fresh_url, "0009")
    rows = await _sql(fresh_url, ("SELECT id, pddl, yaml FROM domains ORDER BY id", {}))
    assert [tuple(r) for r in rows] == [("mine", "p", "y"),
                                        ("shared", "(define (domain shared))", "id: shared")]
    await upgrade_to_head(fresh_url)


async def test_of_two_updates_at_once_one_makes_the_version(fresh_url: str) -> None:
    """Both read version 1; the second's conditional UPDATE waits for the first's commit, then
    finds version 2 and is refused, so no number is made twice and no update is lost unsaid."""
    await upgrade_to_head(fresh_url)
    engine = make_engine(fresh_url)
    sessions = make_sessionmaker(engine)
    texts = {"domain_id": "d", "tenant": "acme", "title": "t", "pddl": "p"}
    try:
        async with sessions() as session:
            await repo.add_domain(session, domain_id="d", title="t", pddl="p", yaml="y1",
                                  tenant="acme", created_by="acme")
            await session.commit()
        async with sessions() as first, sessions() as second:
            made = await repo.add_domain_version(first, **texts, yaml="y2")
            assert made is not None and made.version == 2
            racing = asyncio.ensure_future(repo.add_domain_version(second, **texts, yaml="y3"))
            await asyncio.sleep(0.5)
            assert not racing.done()  # it waits for the first's lock
            await first.commit()
            with pytest.raises(DomainVersionConflictError, match="while this one made version 2"):
                await racing
        async with sessions() as session:
            newest = await repo.get_domain_texts(session, domain_id="d", tenant="acme")
            assert newest is not None and (newest.version, newest.yaml) == (2, "y2")
    finally:
        await engine.dispose()
