"""API keys, tenants, admin-only domain registration, the loopback rule and the rate limit, over
real HTTP against real ``duplex serve`` processes.

The keys are made the way an operator makes them, with ``duplex keys create``. With
``DUPLEX_AUTH=keys`` every ``/v1`` request needs one; each key acts for one tenant (the auth
modes themselves: test_auth_modes.py).
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass

import httpx
import pytest
from conftest import Server
from support.api import (
    P02_TASK,
    Keyed,
    assert_problem,
    backend_params,
    create_keys,
    launch,
    new_databases,
    serve_keyed,
    sse_events,
    wait_up,
)
from support.tasks import LAMPS_DOMAIN, LAMPS_TASK, LAMPS_YAML


@pytest.fixture(scope="module", params=backend_params())
def keyed(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
          ) -> Iterator[Keyed]:
    yield from serve_keyed(request, tmp_path_factory, "keyed")


def _plan(client: httpx.Client, task: str, domain: str = "blocksworld",
          **headers: str) -> httpx.Response:
    return client.post("/v1/plans", json={"domain": domain, "task": task}, headers=headers)


def test_v1_needs_a_valid_key(keyed: Keyed) -> None:
    with keyed.client(None) as anonymous:
        assert anonymous.get("/healthz").status_code == 200  # probes need no key
        assert anonymous.get("/readyz").status_code == 200
        for method, path in (("GET", "/v1/jobs"), ("GET", "/v1/domains"),
                             ("POST", "/v1/plans")):
            response = anonymous.request(method, path, json={"domain": "blocksworld",
                                                             "task": P02_TASK})
            assert_problem(response, 401, "unauthorized")
            assert response.headers["www-authenticate"] == "Bearer"
    for header in (f"Bearer {keyed.alpha}x", f"Basic {keyed.alpha}", "Bearer", keyed.alpha):
        with keyed.server.client(headers={"Authorization": header}) as wrong:
            assert_problem(wrong.get("/v1/jobs"), 401, "unauthorized")
    with keyed.client(keyed.alpha) as alpha:
        assert alpha.get("/v1/jobs").status_code == 200


def test_tenants_see_only_their_own_jobs(keyed: Keyed) -> None:
    task = f"Request ref r{uuid.uuid4().hex[:10]}. {P02_TASK}"
    with keyed.client(keyed.alpha) as alpha, keyed.client(keyed.beta) as beta:
        created = _plan(alpha, task, **{"Idempotency-Key": "shared-key"})
        assert created.status_code == 200, created.text
        job = created.json()
        for path in (f"/v1/jobs/{job['id']}", f"/v1/jobs/{job['id']}/attempts",
                     f"/v1/jobs/{job['id']}/events"):
            assert_problem(beta.get(path), 404, "not_found")
        assert_problem(beta.delete(f"/v1/jobs/{job['id']}"), 404, "not_found")
        assert job["id"] not in {j["id"] for j in beta.get("/v1/jobs").json()["items"]}

        # Alpha still sees it, unchanged; an admin key of the same tenant does too.
        mine = alpha.get(f"/v1/jobs/{job['id']}").json()
        assert mine["status"] == "succeeded" and mine["version"] == job["version"]
        assert job["id"] in {j["id"] for j in alpha.get("/v1/jobs").json()["items"]}
        with keyed.client(keyed.admin) as admin:
            assert admin.get(f"/v1/jobs/{job['id']}").status_code == 200
        events = list(sse_events(alpha, f"/v1/jobs/{job['id']}/events"))
        assert events[-1].event == "end"

        # Idempotency keys are per tenant: the same key from beta is a new job.
        other = _plan(beta, task, **{"Idempotency-Key": "shared-key"})
        assert other.status_code == 200 and other.json()["id"] != job["id"]
        assert "idempotent_replay" not in other.json()


def test_registering_domains_is_for_admins(keyed: Keyed) -> None:
    body = {"pddl": LAMPS_DOMAIN, "yaml": LAMPS_YAML}
    with (keyed.client(keyed.alpha) as alpha, keyed.client(keyed.beta) as beta,
          keyed.client(keyed.admin) as admin):
        assert_problem(alpha.post("/v1/domains", json=body), 403, "forbidden")
        assert_problem(_plan(alpha, LAMPS_TASK, "lamps"), 404, "unknown_domain")

        created = admin.post("/v1/domains", json=body)
        assert created.status_code == 201, created.text
        assert created.headers["location"] == "/v1/domains/lamps"
        detail = created.json()
        assert detail["id"] == "lamps" and detail["builtin"] is False
        assert detail["extraction_schema"]["type"] == "object"
        assert_problem(admin.post("/v1/domains", json=body), 409, "conflict")

        # Registered for tenant alpha: any alpha key can plan with it; beta cannot see it.
        planned = _plan(alpha, LAMPS_TASK, "lamps")
        assert planned.status_code == 200, planned.text
        assert sorted(planned.json()["plan"]) == ["(switch-on l1)", "(switch-on l2)"]
        assert planned.json()["plan_words"] == [s.replace("(switch-on ", "switch on ")[:-1]
                                                for s in planned.json()["plan"]]
        listed = {d["id"]: d for d in alpha.get("/v1/domains").json()["items"]}
        assert listed["lamps"]["builtin"] is False and listed["blocksworld"]["builtin"] is True
        assert "lamps" not in {d["id"] for d in beta.get("/v1/domains").json()["items"]}
        assert_problem(beta.get("/v1/domains/lamps"), 404)
        assert_problem(_plan(beta, LAMPS_TASK, "lamps"), 404, "unknown_domain")

        assert_problem(alpha.delete("/v1/domains/lamps"), 403, "forbidden")
        deleted = admin.delete("/v1/domains/lamps")
        assert deleted.status_code == 204 and deleted.content == b""
        assert_problem(_plan(alpha, LAMPS_TASK, "lamps"), 404, "unknown_domain")
        assert_problem(admin.delete("/v1/domains/lamps"), 404, "not_found")
        assert admin.get("/healthz").status_code == 200  # the 204 left the connection usable


def test_a_shared_domain_is_deleted_only_by_the_tenant_that_shared_it(keyed: Keyed) -> None:
    body = {"pddl": LAMPS_DOMAIN, "yaml": LAMPS_YAML, "public": True}
    with (keyed.client(keyed.beta) as beta, keyed.client(keyed.admin) as admin,
          keyed.client(keyed.beta_admin) as beta_admin):
        assert admin.post("/v1/domains", json=body).status_code == 201
        # Every tenant sees it and plans with it; another tenant's admin cannot take it away.
        assert beta.get("/v1/domains/lamps").status_code == 200
        refused = assert_problem(beta_admin.delete("/v1/domains/lamps"), 403, "forbidden")
        assert "another tenant" in refused["detail"] and "alpha" not in refused["detail"]
        assert beta.get("/v1/domains/lamps").status_code == 200
        assert admin.delete("/v1/domains/lamps").status_code == 204
        assert_problem(beta.get("/v1/domains/lamps"), 404)


@pytest.mark.parametrize(("pddl", "yaml", "code", "says"), [
    ("this is not PDDL", LAMPS_YAML, "pddl_parse_error", "parse"),
    (LAMPS_DOMAIN, "- just\n- a list\n", "invalid_domain", "mapping"),
    (LAMPS_DOMAIN, "id: [unclosed", "invalid_domain", "YAML"),
    # A registered id may differ from the PDDL's name (issue 26), but it must be an id.
    (LAMPS_DOMAIN, LAMPS_YAML.replace("id: lamps", "id: Torches"), "invalid_domain", "Torches"),
    # The worked example must solve: here its goal is unreachable.
    (LAMPS_DOMAIN.replace("(dark ?l)\n", "(lit ?l)\n"), LAMPS_YAML, "invalid_domain", "example"),
])
def test_a_bad_domain_upload_is_422(keyed: Keyed, pddl: str, yaml: str, code: str,
                                    says: str) -> None:
    with keyed.client(keyed.admin) as admin:
        problem = assert_problem(admin.post("/v1/domains", json={"pddl": pddl, "yaml": yaml}),
                                 422, code)
        assert says in problem["detail"]
        assert "lamps" not in {d["id"] for d in admin.get("/v1/domains").json()["items"]}


# --- the loopback rule and the rate limit (SQLite only: neither depends on the database) ------


def _wait_exit(server: Server, timeout_s: float = 60.0) -> int:
    deadline = time.monotonic() + timeout_s
    while server.process.poll() is None:
        assert time.monotonic() < deadline, "the server did not exit"
        time.sleep(0.1)
    return int(server.process.returncode)


@dataclass
class Public:
    refused: Server
    """Asked to bind 0.0.0.0 with ``DUPLEX_AUTH=none``."""
    keyed: Server
    """Bound to 0.0.0.0 (the default auth: keys there) with one key, 3 requests a minute."""
    key: str


@pytest.fixture(scope="module")
def public(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Public]:
    folders = [tmp_path_factory.mktemp("refused"), tmp_path_factory.mktemp("public")]
    refused_url, keyed_url = new_databases("sqlite", folders, migrate=False)
    refused = launch(folders[0], refused_url, {"DUPLEX_AUTH": "none"},
                     host="0.0.0.0")  # starts while the key is made
    try:
        (key,) = create_keys(keyed_url, ("ops", False))
        keyed = launch(folders[1], keyed_url, {"DUPLEX_RATE_LIMIT_PER_MINUTE": "3"},
                       host="0.0.0.0")
        try:
            yield Public(refused, keyed, key)
        finally:
            keyed.stop()
    finally:
        refused.stop()


def test_serve_refuses_a_public_address_without_authentication(public: Public) -> None:
    server = public.refused
    returncode = _wait_exit(server)
    log = server.log.read_text()
    assert returncode != 0, log
    assert "refusing to serve 0.0.0.0 without authentication" in log
    assert "DUPLEX_AUTH=keys" in log and "duplex keys create" in log
    with pytest.raises(httpx.ConnectError):
        httpx.get(server.url + "/healthz", timeout=1)


def test_public_address_with_a_key_and_the_rate_limit(public: Public) -> None:
    server = wait_up(public.keyed)
    assert "auth: keys (every API request needs an API key)" in server.log.read_text()
    with server.client() as anonymous:
        assert_problem(anonymous.get("/v1/domains"), 401, "unauthorized")
    with server.client(headers={"Authorization": f"Bearer {public.key}"}) as client:
        statuses = [client.get("/v1/domains").status_code for _ in range(3)]
        assert statuses == [200, 200, 200]
        limited = client.get("/v1/domains")
        problem = assert_problem(limited, 429, "rate_limited")
        assert "3 requests per minute" in problem["detail"]
        retry_after = int(limited.headers["retry-after"])
        assert 1 <= retry_after <= 20  # one token comes back every 20 s
        assert client.get("/healthz").status_code == 200  # probes are not limited
