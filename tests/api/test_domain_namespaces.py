"""Registered domain ids are per tenant: a tenant's private id is invisible to the others (no
409 that tells them it exists, no id they can squat), and a shared id shadows no private one:
for its own tenant, a private domain wins over a shared one of the same id.

Over real HTTP against real ``duplex serve`` processes (SQLite, and PostgreSQL when given);
the migration (0005) on both backends, with rows written before it.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import httpx
import pytest
from conftest import Server
from sqlalchemy.exc import IntegrityError
from sqlalchemy.ext.asyncio import create_async_engine
from sqlalchemy.pool import NullPool
from support.api import (
    assert_problem,
    backend_params,
    create_keys,
    launch,
    new_database,
    wait_up,
)
from support.db import run_sql
from support.slow import blocksworld_only
from support.tasks import LAMPS_DOMAIN, LAMPS_TASK, LAMPS_YAML

from app.db.migrate import downgrade_to, schema_status, upgrade_to_head

# Three registrations solve their worked examples in the module's first tests.
pytestmark = pytest.mark.timeout(300)

ALPHA = {"pddl": LAMPS_DOMAIN, "yaml": LAMPS_YAML}
"""Tenant alpha's lamps: the plan switches them on."""
BETA = {"pddl": LAMPS_DOMAIN.replace("switch-on", "flip-on"),
        "yaml": LAMPS_YAML.replace("switch-on", "flip-on").replace("title: Lamps",
                                                                   "title: Flip lamps")}
"""Another tenant's lamps of the same id: the plan flips them on."""


@dataclass
class Tenants:
    server: Server
    alpha: str
    """Admin key of tenant alpha."""
    beta: str
    """Admin key of tenant beta."""
    gamma: str
    """A plain key of tenant gamma, which registers nothing."""

    def client(self, key: str) -> httpx.Client:
        return self.server.client(headers={"Authorization": f"Bearer {key}"})


@pytest.fixture(scope="module", params=backend_params())
def tenants(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
            ) -> Iterator[Tenants]:
    folder = tmp_path_factory.mktemp(f"namespaces-{request.param}")
    url = new_database(str(request.param), folder)
    server = launch(folder, url, {"DUPLEX_AUTH": "keys",
                                  "DUPLEX_DOMAINS_DIR": str(blocksworld_only(folder))})
    try:
        alpha, beta, gamma = create_keys(url, ("alpha", True), ("beta", True), ("gamma", False))
        yield Tenants(wait_up(server), alpha, beta, gamma)
    finally:
        server.stop()


@pytest.fixture
def clients(tenants: Tenants) -> Iterator[tuple[httpx.Client, httpx.Client, httpx.Client]]:
    alpha, beta, gamma = (tenants.client(k) for k in (tenants.alpha, tenants.beta, tenants.gamma))
    with alpha, beta, gamma:
        yield alpha, beta, gamma
        for client in (alpha, beta):  # each test starts with no lamps anywhere
            while client.delete("/v1/domains/lamps").status_code == 204:
                pass


def _register(client: httpx.Client, body: dict[str, Any], *, public: bool = False
              ) -> httpx.Response:
    return client.post("/v1/domains", json={**body, "public": public})


def _action(client: httpx.Client) -> str:
    """Which lamps the caller plans with: the action of its plan."""
    planned = client.post("/v1/plans", json={"domain": "lamps", "task": LAMPS_TASK})
    assert planned.status_code == 200, planned.text
    return str(planned.json()["plan"][0].split()[0].lstrip("("))


def _lamps(client: httpx.Client) -> list[str]:
    """The titles of the lamps domains the caller's listing holds."""
    items = client.get("/v1/domains").raise_for_status().json()["items"]
    return [d["title"] for d in items if d["id"] == "lamps"]


def test_tenants_register_the_same_id_privately(clients: tuple[httpx.Client, ...]) -> None:
    alpha, beta, gamma = clients
    assert _register(alpha, ALPHA).status_code == 201
    # Before: 409, which told beta that some tenant holds a private "lamps".
    created = _register(beta, BETA)
    assert created.status_code == 201, created.text
    assert (_action(alpha), _action(beta)) == ("switch-on", "flip-on")
    assert alpha.get("/v1/domains/lamps").json()["title"] == "Lamps"
    assert beta.get("/v1/domains/lamps").json()["title"] == "Flip lamps"
    assert_problem(gamma.get("/v1/domains/lamps"), 404, "not_found")
    assert (_lamps(alpha), _lamps(beta), _lamps(gamma)) == (["Lamps"], ["Flip lamps"], [])
    assert_problem(_register(alpha, ALPHA), 409, "conflict")  # its own id, once per tenant

    assert alpha.delete("/v1/domains/lamps").status_code == 204
    assert_problem(alpha.get("/v1/domains/lamps"), 404, "not_found")
    assert _action(beta) == "flip-on"


def test_a_shared_id_shadows_no_private_one(clients: tuple[httpx.Client, ...]) -> None:
    alpha, beta, gamma = clients
    assert _register(alpha, ALPHA).status_code == 201
    # Before: 409 (alpha's private id leaked to beta), and no tenant could share "lamps".
    shared = _register(beta, BETA, public=True)
    assert shared.status_code == 201, shared.text
    assert (_action(alpha), _action(beta), _action(gamma)) == ("switch-on", "flip-on", "flip-on")
    assert _lamps(alpha) == ["Lamps"] and _lamps(gamma) == ["Flip lamps"]
    assert_problem(_register(beta, BETA, public=True), 409, "conflict")  # one shared "lamps"
    # A tenant's own private and shared "lamps": one would hide the other from it.
    assert_problem(_register(alpha, ALPHA, public=True), 409, "conflict")
    assert_problem(_register(beta, BETA), 409, "conflict")

    # Deleting takes away what the tenant sees: alpha's own, then the shared one shows.
    assert alpha.delete("/v1/domains/lamps").status_code == 204
    assert _action(alpha) == "flip-on" and _lamps(alpha) == ["Flip lamps"]
    assert_problem(alpha.delete("/v1/domains/lamps"), 403, "forbidden")
    assert beta.delete("/v1/domains/lamps").status_code == 204
    assert_problem(gamma.get("/v1/domains/lamps"), 404, "not_found")


def test_a_shared_id_cannot_be_squatted(clients: tuple[httpx.Client, ...]) -> None:
    alpha, beta, gamma = clients
    assert _register(beta, BETA, public=True).status_code == 201
    # Before: 409: whoever shared an id first took it from every tenant.
    mine = _register(alpha, ALPHA)
    assert mine.status_code == 201, mine.text
    assert (_action(alpha), _action(gamma)) == ("switch-on", "flip-on")
    assert alpha.get("/v1/domains/lamps").json()["title"] == "Lamps"
    assert _lamps(alpha) == ["Lamps"]


def test_only_the_registrants_tenant_changes_a_shared_domain(
        clients: tuple[httpx.Client, ...]) -> None:
    alpha, beta, gamma = clients
    assert _register(beta, BETA, public=True).status_code == 201
    refused = assert_problem(alpha.put("/v1/domains/lamps", json=ALPHA), 403, "forbidden")
    assert "only that tenant's admins can change it" in refused["detail"]
    assert_problem(gamma.put("/v1/domains/lamps", json=ALPHA), 403, "forbidden")  # not an admin
    assert _action(gamma) == "flip-on"
    # Its registrant's new version is every tenant's; a tenant's own private one is its own.
    assert beta.put("/v1/domains/lamps", json=ALPHA).json()["version"] == 2
    assert _action(gamma) == "switch-on"
    assert _register(alpha, BETA).status_code == 201
    assert alpha.put("/v1/domains/lamps", json=ALPHA).json()["version"] == 2
    assert (_action(alpha), _action(beta)) == ("switch-on", "switch-on")
    assert alpha.get("/v1/domains/lamps", params={"version": 1}).json()["title"] == "Flip lamps"


# --- the migration, with rows from before it ---------------------------------------------------


async def _sql(url: str, *statements: tuple[str, dict[str, Any]]) -> list[Any]:
    return await run_sql(create_async_engine(url, poolclass=NullPool), *statements)


def _domain(domain_id: str, tenant: str | None, *, keyed: bool = True
            ) -> tuple[str, dict[str, Any]]:
    """An INSERT of a domain row; ``keyed``: with the ``row_id`` that 0005 added."""
    columns = "id, tenant, title, pddl, yaml, created_at, created_by"
    values = ":id, :tenant, :title, '(define)', 'id: x', :at, :tenant"
    params = {"id": domain_id, "tenant": tenant, "title": f"{domain_id}/{tenant}",
              "at": datetime(2026, 12, 1, tzinfo=UTC), "row_id": uuid.uuid4().hex}
    if keyed:
        columns, values = f"row_id, {columns}", f":row_id, {values}"
    return f"INSERT INTO domains ({columns}) VALUES ({values})", params


async def test_the_migration_keeps_the_rows_and_makes_ids_per_tenant(fresh_url: str) -> None:
    await upgrade_to_head(fresh_url)
    await downgrade_to(fresh_url, "0004")
    await _sql(fresh_url, _domain("shared", None, keyed=False),
               _domain("mine", "acme", keyed=False), _domain("theirs", "other", keyed=False))
    with pytest.raises(IntegrityError):  # before: one namespace
        await _sql(fresh_url, _domain("mine", "other", keyed=False))

    await upgrade_to_head(fresh_url)
    rows = await _sql(fresh_url, ("SELECT row_id, id, tenant, title FROM domains ORDER BY id", {}))
    assert [(r.id, r.tenant, r.title) for r in rows] == [
        ("mine", "acme", "mine/acme"), ("shared", None, "shared/None"),
        ("theirs", "other", "theirs/other")]
    assert len({r.row_id for r in rows}) == 3 and all(len(r.row_id) == 32 for r in rows)
    await _sql(fresh_url, _domain("mine", "other"), _domain("shared", "acme"))
    for taken in (_domain("mine", "acme"), _domain("shared", None)):
        with pytest.raises(IntegrityError):
            await _sql(fresh_url, taken)

    # Back to one namespace only when the ids fit in one: said, and nothing changed.
    with pytest.raises(Exception, match=r"'mine'.*'shared'"):
        await downgrade_to(fresh_url, "0004")
    assert (await schema_status(fresh_url)).up_to_date
    await _sql(fresh_url, ("DELETE FROM domains WHERE tenant = 'other' AND id = 'mine'", {}),
               ("DELETE FROM domains WHERE tenant = 'acme' AND id = 'shared'", {}))
    await downgrade_to(fresh_url, "0004")
    rows = await _sql(fresh_url, ("SELECT id, tenant FROM domains ORDER BY id", {}))
    assert [(r.id, r.tenant) for r in rows] == [
        ("mine", "acme"), ("shared", None), ("theirs", "other")]

