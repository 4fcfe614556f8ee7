"""Auth modes (``DUPLEX_AUTH``) are decided by configuration, never by the key table: over real
HTTP against real ``duplex serve`` processes, keys made and revoked with the real ``duplex keys``
commands. Also who may read ``/metrics`` (``DUPLEX_METRICS_PUBLIC``).

- ``auto`` (the default) is ``none`` on a loopback bind and ``keys`` on any other;
- ``keys``: a valid key or 401, whatever the key table holds (none at all, all revoked);
- ``none``: loopback only, at start-up and per request (peer address, no proxy in between).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import ROOT, Server
from support.api import (
    assert_problem,
    backend_params,
    create_keys,
    launch,
    new_database,
    new_databases,
    wait_up,
)
from support.slow import blocksworld_only

from app.api.auth import KEY_CACHE_TTL_S, AuthConfigError
from app.config import AuthMode, Settings
from app.main import create_app
from app.planning.domains.library import load_library

# Three servers start in the module's first test, on a machine other tests share.
pytestmark = pytest.mark.timeout(300)


def duplex(database_url: str, *args: str) -> subprocess.CompletedProcess[str]:
    """Run the real ``duplex`` command line on a database."""
    return subprocess.run([sys.executable, "-m", "app.cli", *args], cwd=ROOT, text=True,
                          capture_output=True, timeout=120, check=False,
                          env={**os.environ, "DATABASE_URL": database_url})


def make_key(database_url: str, tenant: str, *, admin: bool = False) -> dict[str, Any]:
    done = duplex(database_url, "keys", "create", "--tenant", tenant, "--json",
                  *(["--admin"] if admin else []))
    assert done.returncode == 0, done.stderr
    data: dict[str, Any] = json.loads(done.stdout)
    return data


def bearer(server: Server, secret: str | None) -> httpx.Client:
    return server.client(headers={"Authorization": f"Bearer {secret}"} if secret else {})


@dataclass
class Servers:
    public: Server
    """Bound to 0.0.0.0 with the default ``DUPLEX_AUTH`` and no key at start;
    ``DUPLEX_METRICS_PUBLIC=1``."""
    public_db: str
    local_none: Server
    """``DUPLEX_AUTH=none`` on 127.0.0.1, on a database that holds a (non-admin) key."""
    none_key: str
    local_keys: Server
    """``DUPLEX_AUTH=keys`` on 127.0.0.1 with one key; /metrics not public."""
    keys_key: str


@pytest.fixture(scope="module")
def servers(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Servers]:
    base = tmp_path_factory.mktemp("auth")
    env = {"DUPLEX_DOMAINS_DIR": str(blocksworld_only(base))}
    # `duplex serve` and `duplex keys create` migrate SQLite themselves.
    urls = new_databases("sqlite", [base / n for n in ("public", "none", "keys")], migrate=False)
    started = [launch(base / "public", urls[0], {**env, "DUPLEX_METRICS_PUBLIC": "1"},
                      host="0.0.0.0")]
    try:
        (none_key,), (keys_key,) = create_keys(urls[1], ("ops", False)), create_keys(
            urls[2], ("ops", False))
        started += [launch(base / "none", urls[1], {**env, "DUPLEX_AUTH": "none"}),
                    launch(base / "keys", urls[2], {**env, "DUPLEX_AUTH": "keys"})]
        public, local_none, local_keys = (wait_up(s) for s in started)
        yield Servers(public, urls[0], local_none, none_key, local_keys, keys_key)
    finally:
        for server in started:
            server.stop()


def _locked(server: Server, secret: str | None = None) -> None:
    """Every API request is a 401 problem; the probes still answer."""
    with bearer(server, secret) as client:
        for method, path in (("GET", "/v1/jobs"), ("GET", "/v1/domains"),
                             ("DELETE", "/v1/domains/lamps"), ("POST", "/v1/solve")):
            response = client.request(method, path, json={"domain": "blocksworld",
                                                          "problem_pddl": "(define)"})
            assert_problem(response, 401, "unauthorized")
            assert response.headers["www-authenticate"] == "Bearer"
        assert client.get("/healthz").status_code == 200


def test_a_public_bind_is_keys_mode_even_before_any_key_exists(servers: Servers) -> None:
    # Before: refused to start without a key, and served everyone as admin once none was left.
    assert "auth: keys" in servers.public.log.read_text()
    _locked(servers.public)


def test_revoking_every_key_leaves_everyone_locked_out(servers: Servers) -> None:
    made = make_key(servers.public_db, "ops", admin=True)
    with bearer(servers.public, made["key"]) as admin:
        assert admin.get("/v1/jobs").status_code == 200
        assert_problem(admin.delete("/v1/domains/lamps"), 404, "not_found")  # an admin's answer
    revoked = duplex(servers.public_db, "keys", "revoke", made["id"])
    assert revoked.returncode == 0, revoked.stderr
    time.sleep(KEY_CACHE_TTL_S + 0.5)
    # No usable key left in the table: still keys mode, never the anonymous admin.
    _locked(servers.public, made["key"])
    _locked(servers.public)


def test_none_mode_serves_loopback_without_a_key_whatever_the_table_holds(
        servers: Servers) -> None:
    log = servers.local_none.log.read_text()
    assert "auth: none" in log
    assert "API keys exist but are not required" in log  # said, not silently ignored
    with bearer(servers.local_none, None) as anonymous:
        assert anonymous.get("/v1/jobs").status_code == 200
        assert_problem(anonymous.delete("/v1/domains/lamps"), 404, "not_found")  # admin
    # A key that is sent is still checked, and acts for its own tenant.
    with bearer(servers.local_none, servers.none_key + "x") as wrong:
        assert_problem(wrong.get("/v1/jobs"), 401, "unauthorized")
    with bearer(servers.local_none, servers.none_key) as keyed:
        assert_problem(keyed.delete("/v1/domains/lamps"), 403, "forbidden")


@pytest.mark.parametrize("relayed", [
    {"X-Forwarded-For": "203.0.113.9"},
    {"Forwarded": "for=203.0.113.9;proto=https"},
    {"X-Real-IP": "203.0.113.9"},
])
def test_none_mode_refuses_a_request_a_proxy_relayed(servers: Servers,
                                                     relayed: dict[str, str]) -> None:
    # A reverse proxy on the same machine connects from loopback on behalf of anyone.
    with servers.local_none.client(headers=relayed) as client:
        problem = assert_problem(client.get("/v1/jobs"), 403, "forbidden")
        assert "DUPLEX_AUTH=none" in problem["detail"]
        assert client.get("/healthz").status_code == 200


def test_keys_mode_on_loopback_needs_a_key_and_so_do_the_metrics(servers: Servers) -> None:
    _locked(servers.local_keys)
    with bearer(servers.local_keys, None) as anonymous:
        assert_problem(anonymous.get("/metrics"), 401, "unauthorized")
    with bearer(servers.local_keys, servers.keys_key) as keyed:
        metrics = keyed.get("/metrics")
        assert metrics.status_code == 200 and "duplex_http_requests_total" in metrics.text


def test_metrics_public_opens_the_metrics_only(servers: Servers) -> None:
    with bearer(servers.public, None) as anonymous:
        metrics = anonymous.get("/metrics")
        assert metrics.status_code == 200 and "duplex_http_requests_total" in metrics.text
        assert_problem(anonymous.get("/v1/jobs"), 401, "unauthorized")


# --- the start-up check and the per-request peer check, in-process ----------------------------


@pytest.fixture(scope="module")
def library_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return blocksworld_only(tmp_path_factory.mktemp("library"))


@pytest.mark.parametrize("host", ["0.0.0.0", "192.0.2.7", "::", "example.org"])
def test_none_mode_refuses_to_start_off_loopback(host: str) -> None:
    with pytest.raises(AuthConfigError, match=r"DUPLEX_AUTH=none.*loopback"):
        create_app(Settings(auth=AuthMode.NONE, cache_dir=None), host=host)


async def test_none_mode_checks_the_peer_of_every_request(tmp_path: Path, library_dir: Path
                                                          ) -> None:
    # Started without a known bind address (as `uvicorn --factory` does): allowed, and each
    # request's peer address is checked instead.
    url = f"sqlite+aiosqlite:///{tmp_path / 'duplex.db'}"
    # The client's Host is "duplex": allowed by name, as the Host check under none requires.
    settings = Settings(database_url=url, cache_dir=None, auth=AuthMode.NONE,
                        allowed_hosts=("duplex",))
    app = create_app(settings, library=load_library(library_dir, validate=False))
    async with app.router.lifespan_context(app):
        for peer, status in (("127.0.0.1", 200), ("::1", 200), ("::ffff:127.0.0.1", 200),
                             ("192.0.2.7", 403), ("fd00::2", 403), ("testclient", 403)):
            transport = httpx.ASGITransport(app=app, client=(peer, 40000))
            async with httpx.AsyncClient(transport=transport, base_url="http://duplex") as client:
                response = await client.get("/v1/jobs")
                assert response.status_code == status, (peer, response.text)
                assert (await client.get("/healthz")).status_code == 200


@pytest.mark.parametrize(("host", "mode"), [
    ("127.0.0.1", AuthMode.NONE), ("::1", AuthMode.NONE), ("localhost", AuthMode.NONE),
    ("0.0.0.0", AuthMode.KEYS), ("192.0.2.7", AuthMode.KEYS), (None, AuthMode.KEYS),
])
def test_auto_is_resolved_once_from_the_bind_address(host: str | None, mode: AuthMode) -> None:
    app = create_app(Settings(cache_dir=None), host=host)
    assert app.state.auth_mode is mode


# --- duplex keys list / revoke ----------------------------------------------------------------


@pytest.mark.parametrize("backend", backend_params())
def test_keys_list_and_revoke(backend: str, tmp_path: Path) -> None:
    url = new_database(backend, tmp_path)
    ops = make_key(url, "ops", admin=True)
    robot = make_key(url, "robot")

    listed = duplex(url, "keys", "list", "--json")
    assert listed.returncode == 0, listed.stderr
    items = json.loads(listed.stdout)["items"]
    assert [(k["id"], k["tenant"], k["admin"], k["revoked_at"]) for k in items] == [
        (ops["id"], "ops", True, None), (robot["id"], "robot", False, None)]
    assert items[0]["prefix"] == ops["key"][:8] and items[0]["created_at"]
    for secret in (ops["key"], robot["key"]):
        assert secret not in listed.stdout  # shown once, at creation
    only = json.loads(duplex(url, "keys", "list", "--tenant", "robot", "--json").stdout)
    assert [k["id"] for k in only["items"]] == [robot["id"]]

    revoked = duplex(url, "keys", "revoke", robot["id"])
    assert revoked.returncode == 0 and robot["id"] in revoked.stdout, revoked.stderr
    again = duplex(url, "keys", "revoke", robot["id"])
    assert again.returncode == 1 and "no active key" in again.stderr
    unknown = duplex(url, "keys", "revoke", "0" * 32)
    assert unknown.returncode == 1 and "no active key" in unknown.stderr

    after = json.loads(duplex(url, "keys", "list", "--json").stdout)["items"]
    assert [k["revoked_at"] is None for k in after] == [True, False]
    text = duplex(url, "keys", "list").stdout
    assert ops["id"] in text and robot["id"] in text and "revoked" in text
