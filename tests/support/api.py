"""Helpers for the HTTP API tests (test_api*.py): servers, keys, problem bodies, SSE.

No tests here. The API tests run real ``duplex serve`` processes (see conftest.launch_server) and
talk to them over HTTP with httpx; several servers start at once because a start-up costs a few
seconds of CPU (the domain library solves every worked example).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import (
    BENCH,
    POSTGRES_URL,
    QUICK,
    ROOT,
    Server,
    fresh_postgres_database,
    launch_server,
)
from conftest import wait_up as wait_up  # re-exported: the API tests import it from here

BLOCKS = BENCH / "llmp" / "blocksworld"
P02_TASK = (BLOCKS / "p02.nl").read_text()
P02_PROBLEM = (BLOCKS / "p02.pddl").read_text()
BENCH_DOMAIN = (BLOCKS / "domain.pddl").read_text()
"""The benchmark's own domain text: named ``blocksworld-4ops``, unlike the built-in."""

# The offline rule-based extractor reads the state but not this goal phrasing: the fast path
# ends with an empty goal (invalid_extraction) and the job goes to the slow system.
UNREAD_GOAL_TASK = (
    "You have 3 blocks. b1 is on the table. b2 is on the table. b3 is on top of b1. "
    "b2 is clear. b3 is clear. Your arm is empty. Your goal is to have b1 resting upon b2."
)
UNREAD_GOAL_EXTRACTION: dict[str, Any] = {
    "objects": [{"name": n, "type": "object"} for n in ("b1", "b2", "b3")],
    "init": [
        {"predicate": "on-table", "args": ["b1"]},
        {"predicate": "on-table", "args": ["b2"]},
        {"predicate": "on", "args": ["b3", "b1"]},
        {"predicate": "clear", "args": ["b2"]},
        {"predicate": "clear", "args": ["b3"]},
        {"predicate": "arm-empty", "args": []},
    ],
    "goal": [{"predicate": "on", "args": ["b1", "b2"]}],
}

PROBLEM_KEYS = {"type", "title", "status", "detail", "code"}
FINAL = {"succeeded", "failed", "cancelled"}


def backend_params() -> list[Any]:
    """Module-scoped backends: SQLite always, PostgreSQL when the test script started one."""
    return ["sqlite", pytest.param("postgres", marks=pytest.mark.skipif(
        not POSTGRES_URL, reason="no PostgreSQL here (DUPLEX_TEST_POSTGRES_URL unset)"))]


def _cli(database_url: str, *args: str) -> subprocess.Popen[str]:
    import os

    if QUICK:
        pytest.skip("./test --quick runs no CLI process over a database (./test runs it)")
    return subprocess.Popen([sys.executable, "-m", "app.cli", *args], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "DATABASE_URL": database_url})


def _finish(proc: subprocess.Popen[str]) -> str:
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    return out


def new_databases(backend: str, folders: list[Path], *, migrate: bool = True) -> list[str]:
    """Fresh databases of the given backend, one per folder, migrated (in parallel) with
    ``duplex migrate`` if asked. The embedded SQLite default also migrates itself."""
    urls = []
    for folder in folders:
        folder.mkdir(parents=True, exist_ok=True)
        urls.append(fresh_postgres_database() if backend == "postgres"
                    else f"sqlite+aiosqlite:///{folder / 'duplex.db'}")
    if migrate:
        for proc in [_cli(url, "migrate") for url in urls]:
            _finish(proc)
    return urls


def new_database(backend: str, folder: Path, *, migrate: bool = True) -> str:
    (url,) = new_databases(backend, [folder], migrate=migrate)
    return url


def create_keys(database_url: str, *specs: tuple[str, bool]) -> list[str]:
    """Create API keys with ``duplex keys create`` (in parallel, on a migrated database);
    return their secrets."""
    procs = [_cli(database_url, "keys", "create", "--tenant", tenant, "--json",
                  *(["--admin"] if admin else []))
             for tenant, admin in specs]
    secrets = []
    for (tenant, admin), proc in zip(specs, procs, strict=True):
        data = json.loads(_finish(proc))
        assert data["tenant"] == tenant and data["admin"] is admin
        assert data["key"].startswith("dpx_")
        secrets.append(str(data["key"]))
    return secrets


def launch(folder: Path, database_url: str, env: dict[str, str] | None = None, *,
           host: str = "127.0.0.1") -> Server:
    """Start a server process in ``folder`` without waiting for it (see wait_up)."""
    folder.mkdir(parents=True, exist_ok=True)
    return launch_server(folder, database_url=database_url, env=env, host=host)


def serve_sqlite(folder: Path, env: dict[str, str]) -> Iterator[str]:
    """Yield the URL of a real server on a fresh SQLite file in ``folder``; stop it after (for
    module-scoped fixtures: ``yield from serve_sqlite(...)``)."""
    server = wait_up(launch(folder, f"sqlite+aiosqlite:///{folder / 'duplex.db'}", env))
    try:
        yield server.url
    finally:
        server.stop()


def url_client(url: str) -> Iterator[httpx.Client]:
    """Yield an httpx client on ``url`` with a generous timeout (a loaded machine)."""
    with httpx.Client(base_url=url, timeout=120.0) as client:
        yield client


def restart(server: Server, folder: Path) -> Server:
    """Stop the process and start a new one on the same database and settings."""
    server.stop()
    assert server.process.returncode is not None
    return wait_up(launch(folder, server.env["DATABASE_URL"], server.env))


def assert_problem(response: httpx.Response, status: int, code: str | None = None
                   ) -> dict[str, Any]:
    """Every 4xx/5xx is an RFC 9457 problem: its media type and its five members."""
    assert response.status_code == status, response.text
    assert response.headers["content-type"].startswith("application/problem+json")
    body: dict[str, Any] = response.json()
    assert set(body) >= PROBLEM_KEYS, body
    assert body["status"] == status
    assert body["type"].endswith("/" + body["code"])
    assert body["title"] and body["detail"]
    if code is not None:
        assert body["code"] == code, body
    return body


def wait_final(client: httpx.Client, job_id: str, timeout_s: float = 30.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout_s
    while True:
        body: dict[str, Any] = client.get(f"/v1/jobs/{job_id}").raise_for_status().json()
        if body["status"] in FINAL:
            return body
        assert time.monotonic() < deadline, f"job still {body['status']}: {body}"
        time.sleep(0.1)


def wait_status(client: httpx.Client, job_id: str, status: str, timeout_s: float = 15.0
                ) -> dict[str, Any]:
    deadline = time.monotonic() + timeout_s
    while True:
        body: dict[str, Any] = client.get(f"/v1/jobs/{job_id}").raise_for_status().json()
        if body["status"] == status:
            return body
        assert body["status"] not in FINAL, body
        assert time.monotonic() < deadline, f"job still {body['status']}: {body}"
        time.sleep(0.05)


@dataclass(frozen=True)
class Event:
    event: str
    data: dict[str, Any]
    id: str | None


def sse_events(client: httpx.Client, path: str, timeout_s: float = 30.0) -> Iterator[Event]:
    """Read a server-sent event stream to its end (the server closes it)."""
    with client.stream("GET", path, timeout=timeout_s) as response:
        assert response.status_code == 200, response.read()
        assert response.headers["content-type"].startswith("text/event-stream")
        fields: dict[str, str] = {}
        data: list[str] = []
        for line in response.iter_lines():
            if line == "":
                if data:
                    yield Event(fields.get("event", "message"), json.loads("\n".join(data)),
                                fields.get("id"))
                fields, data = {}, []
                continue
            if line.startswith(":"):
                continue
            name, _, value = line.partition(":")
            value = value[1:] if value.startswith(" ") else value
            if name == "data":
                data.append(value)
            else:
                fields[name] = value


@dataclass
class Keyed:
    """A server in ``keys`` mode with plain keys of tenants alpha and beta and an admin key of each."""

    server: Server
    alpha: str
    beta: str
    admin: str
    """An admin key of tenant alpha."""
    beta_admin: str

    def client(self, key: str | None) -> httpx.Client:
        headers = {"Authorization": f"Bearer {key}"} if key else {}
        return self.server.client(headers=headers)


def serve_keyed(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory,
                prefix: str, env: dict[str, str] | None = None,
                folder: Path | None = None) -> Iterator[Keyed]:
    """Serve a ``keys``-mode server on the backend ``request.param`` for a module's tests, with
    ``env`` besides, in ``folder`` (default: a new one)."""
    folder = folder or tmp_path_factory.mktemp(f"{prefix}-{request.param}")
    url = new_database(str(request.param), folder)
    # Keys are looked up on every request: they can be made while the server starts.
    server = launch(folder, url, {"DUPLEX_AUTH": "keys", **(env or {})})
    try:
        alpha, beta, admin, beta_admin = create_keys(
            url, ("alpha", False), ("beta", False), ("alpha", True), ("beta", True))
        yield Keyed(wait_up(server), alpha, beta, admin, beta_admin)
    finally:
        server.stop()


def module_client(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory,
                  prefix: str) -> Iterator[httpx.Client]:
    """A client of a real server on a fresh database of the fixture's backend
    (``request.param``), for a module-scoped fixture: ``yield from module_client(...)``."""
    folder = tmp_path_factory.mktemp(f"{prefix}-{request.param}")
    server = wait_up(launch(folder, new_database(str(request.param), folder)))
    try:
        with server.client() as c:
            yield c
    finally:
        server.stop()
