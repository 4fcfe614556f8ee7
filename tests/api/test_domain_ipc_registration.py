"""Registering PDDL as the IPC writes it (issue 26, item 5). A built-in's alias never blocks a
tenant's own domain: ``gripper-strips`` is an alias of the built-in ``grippers`` (a different
formulation), and the IPC's own gripper domain is named that. Ids and aliases resolve within
the tenant first; a true clash (a built-in's id, an id the tenant holds) is a 409 that names
the fix. A requirement the planner does not support is a typed 422 that names it.

Over real HTTP against a real ``duplex serve`` whose library is the built-in grippers alone.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from support.api import Keyed, assert_problem, backend_params, serve_keyed
from support.tasks import LAMPS_DOMAIN, LAMPS_TASK, LAMPS_YAML, ROADS

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.timeout(300)


def _lamps_as(domain_id: str) -> dict[str, Any]:
    """The lamps domain, its PDDL and yaml both named ``domain_id``."""
    return {"pddl": LAMPS_DOMAIN.replace("(domain lamps)", f"(domain {domain_id})"),
            "yaml": LAMPS_YAML.replace("id: lamps", f"id: {domain_id}")}


@pytest.fixture(scope="module", params=backend_params())
def tenants(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
            ) -> Iterator[Keyed]:
    folder = tmp_path_factory.mktemp(f"aliases-{request.param}")
    domains = folder / "domains"
    domains.mkdir()
    # A link, not a copy: the built-in itself, with its alias.
    (domains / "grippers").symlink_to(ROOT / "domains" / "grippers", target_is_directory=True)
    yield from serve_keyed(request, tmp_path_factory, "aliases",
                           {"DUPLEX_DOMAINS_DIR": str(domains)}, folder)


def _plan_action(client: httpx.Client, domain: str, task: str) -> str:
    planned = client.post("/v1/plans", json={"domain": domain, "task": task})
    assert planned.status_code == 200, planned.text
    return str(planned.json()["plan"][0].split()[0].lstrip("("))


def test_an_alias_of_a_built_in_blocks_no_tenant_domain(tenants: Keyed) -> None:
    with tenants.client(tenants.admin) as alpha, tenants.client(tenants.beta_admin) as beta:
        # Before: 409 "'gripper-strips' is a built-in domain".
        created = alpha.post("/v1/domains", json=_lamps_as("gripper-strips"))
        assert created.status_code == 201, created.text
        own = alpha.get("/v1/domains/gripper-strips").json()
        assert (own["id"], own["title"], own["builtin"]) == ("gripper-strips", "Lamps", False)
        assert _plan_action(alpha, "gripper-strips", LAMPS_TASK) == "switch-on"
        # Another tenant still reaches the built-in through its alias.
        other = beta.get("/v1/domains/gripper-strips").json()
        assert (other["id"], other["builtin"]) == ("grippers", True)
        listed = {d["id"]: d["builtin"] for d in alpha.get("/v1/domains").json()["items"]}
        assert listed == {"grippers": True, "gripper-strips": False}

        again = assert_problem(alpha.post("/v1/domains", json=_lamps_as("gripper-strips")),
                               409, "conflict")
        assert "already has a domain 'gripper-strips'" in again["detail"]
        assert "set the yaml's 'id' to one that is free" in again["detail"]
        assert "DELETE /v1/domains/gripper-strips" in again["detail"]
        assert again["domain_id"] == "gripper-strips"

        # Before: 409 "a built-in domain and cannot be deleted" for the tenant's own domain.
        assert alpha.delete("/v1/domains/gripper-strips").status_code == 204
        assert alpha.get("/v1/domains/gripper-strips").json()["id"] == "grippers"


def test_a_built_in_id_is_a_clash_that_names_the_fix(tenants: Keyed) -> None:
    with tenants.client(tenants.admin) as alpha:
        drafted = {"pddl": _lamps_as("grippers")["pddl"]}
        clash = assert_problem(alpha.post("/v1/domains", json=drafted), 409, "conflict")
        assert clash["detail"].startswith("'grippers' is the id of a built-in domain")
        assert "set 'id' in the body to one that is free, e.g. \"grippers-own\"" in clash["detail"]
        assert clash["domain_id"] == "grippers"
        renamed = alpha.post("/v1/domains", json={**drafted, "id": "grippers-own"})
        assert renamed.status_code == 201, renamed.text
        assert alpha.delete("/v1/domains/grippers-own").status_code == 204


def test_an_unsupported_requirement_is_a_typed_refusal(tenants: Keyed) -> None:
    temporal = LAMPS_DOMAIN.replace("(:requirements :strips :typing)",
                                  "(:requirements :strips :typing :durative-actions)")
    with tenants.client(tenants.admin) as alpha:
        refused = assert_problem(alpha.post("/v1/domains", json={"pddl": temporal}),
                                 422, "unsupported_requirement")
        assert refused["requirements"] == [":durative-actions"]
        assert "requires :durative-actions (temporal actions)" in refused["detail"]


def test_a_domain_with_action_costs_shows_its_functions(tenants: Keyed) -> None:
    """Before, the numeric functions a task states values of were only in the yaml."""
    with tenants.client(tenants.admin) as alpha:
        created = alpha.post("/v1/domains", json={"pddl": ROADS, "id": "roads-own"})
        assert created.status_code == 201, created.text
        shown = alpha.get("/v1/domains/roads-own").json()
        function = shown["functions"]["road-length"]
        assert function["arg_types"] == [["location"], ["location"]], function
        assert function["drafted"] is True and function["templates"], function
        assert "{2}" in function["templates"][0], function
        assert alpha.get("/v1/domains/grippers").json()["functions"] == {}
        assert alpha.delete("/v1/domains/roads-own").status_code == 204
