"""Shared fixtures: a real server over HTTP on SQLite (and PostgreSQL when CI provides one)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest
from fake_llm import fake_llm  # noqa: F401  (the scripted OpenAI-compatible server fixture)

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT.parent / "shared" / "bench"
POSTGRES_URL = os.environ.get("DUPLEX_TEST_POSTGRES_URL")
REDIS_URL = os.environ.get("DUPLEX_TEST_REDIS_URL")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def database_urls(tmp: Path) -> dict[str, str]:
    """The backends available here: SQLite always, PostgreSQL when the test script started one."""
    urls = {"sqlite": f"sqlite+aiosqlite:///{tmp / 'duplex.db'}"}
    if POSTGRES_URL:
        urls["postgres"] = POSTGRES_URL
    return urls


def fresh_postgres_database() -> str:
    """Create a new empty database on the test PostgreSQL and return its URL."""
    import asyncio

    import asyncpg

    assert POSTGRES_URL
    name = f"t_{uuid.uuid4().hex[:12]}"
    dsn = POSTGRES_URL.replace("postgresql+asyncpg://", "postgresql://")

    async def create() -> None:
        conn = await asyncpg.connect(dsn)
        try:
            await conn.execute(f'CREATE DATABASE "{name}"')
        finally:
            await conn.close()

    asyncio.run(create())
    base, _, _ = POSTGRES_URL.rpartition("/")
    return f"{base}/{name}"


@dataclass
class Server:
    url: str
    process: subprocess.Popen[bytes]
    env: dict[str, str]
    log: Path

    def client(self, **kwargs: object) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=60.0, **kwargs)  # type: ignore[arg-type]

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


def start_server(tmp: Path, *, database_url: str, env: dict[str, str] | None = None,
                 host: str = "127.0.0.1", expect_up: bool = True) -> Server:
    """Start ``duplex serve`` as a real process and wait until /healthz answers."""
    port = free_port()
    full_env = {**os.environ, "DATABASE_URL": database_url, "DUPLEX_SWEEP_INTERVAL_S": "1",
                **(env or {})}
    if "REDIS_URL" not in (env or {}):
        full_env.pop("REDIS_URL", None)
    log = tmp / f"server-{port}.log"
    with log.open("wb") as log_file:  # the child keeps its own copy of the descriptor
        process = subprocess.Popen(
            [sys.executable, "-m", "app.cli", "serve", "--host", host, "--port", str(port)],
            cwd=ROOT, env=full_env, stdout=log_file, stderr=subprocess.STDOUT,
        )
    server = Server(f"http://127.0.0.1:{port}", process, full_env, log)
    if not expect_up:
        return server
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"server exited: {log.read_text()[-3000:]}")
        try:
            if httpx.get(server.url + "/healthz", timeout=1).status_code == 200:
                return server
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    server.stop()
    raise RuntimeError(f"server did not start: {log.read_text()[-3000:]}")


@pytest.fixture(params=["sqlite", "postgres"])
def db_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "postgres":
        if not POSTGRES_URL:
            pytest.skip("no PostgreSQL here (DUPLEX_TEST_POSTGRES_URL unset; ./test starts one)")
        return fresh_postgres_database()
    return f"sqlite+aiosqlite:///{tmp_path / 'duplex.db'}"


@pytest.fixture
def server(db_url: str, tmp_path: Path) -> Iterator[Server]:
    """A real ``duplex serve`` on a fresh database, embedded worker, rules extractor."""
    if not db_url.startswith("sqlite"):
        subprocess.run([sys.executable, "-m", "app.cli", "migrate"], cwd=ROOT, check=True,
                       env={**os.environ, "DATABASE_URL": db_url}, capture_output=True)
    srv = start_server(tmp_path, database_url=db_url)
    yield srv
    srv.stop()
