"""Shared fixtures: a real server over HTTP on SQLite (and PostgreSQL when CI provides one)."""

from __future__ import annotations

import asyncio
import os
import socket
import subprocess
import sys
import time
import uuid
from collections.abc import Generator, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest
from fakes.fake_llm import fake_llm  # noqa: F401  (the scripted OpenAI-compatible server fixture)
from sqlalchemy import delete
from sqlalchemy.engine import make_url
from sqlalchemy.ext.asyncio import AsyncEngine, create_async_engine
from sqlalchemy.pool import NullPool

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT.parent / "shared" / "bench"
POSTGRES_URL = os.environ.get("DUPLEX_TEST_POSTGRES_URL")
REDIS_URL = os.environ.get("DUPLEX_TEST_REDIS_URL")
QUICK = os.environ.get("DUPLEX_TEST_QUICK") == "1"
# Servers, workers and in-process Settings of the suite answer first plans only, as every test
# written before background improvement expects (its versions, attempts, streams); the
# improvement tests ask for it per request (tests/api/test_plan_improvement.py).
os.environ.setdefault("DUPLEX_PLAN_QUALITY", "first")
"""``./test --quick``: in-process tests on SQLite only: no server or worker process, browser,
Redis or PostgreSQL (``launch_server`` and ``support.slow.start_worker`` skip)."""
QUICK_LEAVES_OUT = (
    "tests/workers/",  # arq worker processes on Redis
    "tests/api/test_dashboard.py", "tests/api/test_dashboard_pages.py",  # Chromium
    "tests/api/test_host_check.py::test_the_dashboard_under_a_rebound_name_in_chromium",
    # The CLI as processes, one interpreter start each (15-40 s a test in the quick run).
    "tests/api/test_api_plan_export.py::test_cli_prints_the_plan_in_each_format",
    "tests/api/test_api_solve_quality.py::test_the_cli_flag",
    "tests/db/test_migrations.py::test_alembic_command_line_agrees",
    "tests/perf/test_load_smoke.py",
)


@pytest.fixture
def no_llm(monkeypatch: pytest.MonkeyPatch) -> None:
    """No LLM configured, whatever the environment says: the rules and the oracle only."""
    for name in ("BASE_URL", "MODEL", "API_KEY"):
        monkeypatch.delenv(f"DUPLEX_FAST_LLM_{name}", raising=False)
        monkeypatch.delenv(f"DUPLEX_SLOW_LLM_{name}", raising=False)


def pytest_configure(config: pytest.Config) -> None:
    # Without it, some thirty modules fail at import on a missing task file: one clear word.
    if not BENCH.is_dir():
        raise pytest.UsageError(
            f"{BENCH} is missing: the tests read the shared benchmark suites from ../shared/bench "
            "beside the clone (CI has it); put it there (or link it) and run the tests again")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The quick tier leaves out what needs a browser, PostgreSQL, Redis or a long run."""
    if not QUICK:
        return
    kept, left_out = [], []
    for item in items:
        # PostgreSQL parametrizations skip by themselves: ./test --quick starts no server.
        heavy = (item.nodeid.startswith(QUICK_LEAVES_OUT)
                 or any(item.get_closest_marker(m) for m in ("slow", "postgres", "redis")))
        (left_out if heavy else kept).append(item)
    config.hook.pytest_deselected(items=left_out)
    items[:] = kept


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


async def _postgres_admin(sql: str) -> None:
    assert POSTGRES_URL
    # CREATE/DROP DATABASE refuse to run inside a transaction.
    engine = create_async_engine(POSTGRES_URL, isolation_level="AUTOCOMMIT", poolclass=NullPool)
    try:
        async with engine.connect() as connection:
            await connection.exec_driver_sql(sql)
    finally:
        await engine.dispose()


_CREATED_DATABASES: set[str] = set()
"""Every database ``fresh_postgres_database`` made in this test session: the helpers that call
it are plain functions (no fixture to tear down with), so the session's end drops them all."""


def fresh_postgres_database(prefix: str = "t") -> str:
    """Create a new empty database on the test PostgreSQL and return its URL (dropped at the
    end of the test session at the latest)."""
    assert POSTGRES_URL
    name = f"{prefix}_{uuid.uuid4().hex[:12]}"
    asyncio.run(_postgres_admin(f'CREATE DATABASE "{name}"'))
    _CREATED_DATABASES.add(name)
    return make_url(POSTGRES_URL).set(database=name).render_as_string(hide_password=False)


def _drop_database(name: str) -> None:
    asyncio.run(_postgres_admin(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
    _CREATED_DATABASES.discard(name)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Drop the databases the session made and did not drop itself (servers have stopped by
    now: fixtures are torn down first)."""
    for name in sorted(_CREATED_DATABASES):
        _drop_database(name)


LOG_TAIL_CHARS = 3000


def _process_logs(item: pytest.Item) -> list[Path]:
    """The logs of the server and worker processes a test ran with: those under its tmp_path
    (started in the test) and those of the servers and services among its fixtures."""
    funcargs: dict[str, object] = getattr(item, "funcargs", {})
    logs: list[Path] = []
    tmp = funcargs.get("tmp_path")
    if isinstance(tmp, Path):
        logs.extend(sorted(tmp.glob("**/*.log")))
    for value in funcargs.values():
        for holder in (value, getattr(value, "server", None), *getattr(value, "workers", ())):
            log = getattr(holder, "log", None)
            if isinstance(log, Path) and log not in logs:
                logs.append(log)
    return [log for log in logs if log.is_file()]


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]
                              ) -> Generator[None, pytest.TestReport, pytest.TestReport]:
    """A failed test's report carries the tails of its processes' logs: a CI failure in a
    server or worker then shows what that process said."""
    report: pytest.TestReport = yield
    if report.failed and call.when == "call":
        for log in _process_logs(item):
            report.sections.append((f"log {log.name}",
                                    log.read_text(errors="replace")[-LOG_TAIL_CHARS:]))
    return report


@contextmanager
def scratch_postgres_database(prefix: str) -> Iterator[str]:
    """A fresh database on the test PostgreSQL, dropped when the block ends; skips the test
    where no PostgreSQL was given."""
    if not POSTGRES_URL:
        pytest.skip("DUPLEX_TEST_POSTGRES_URL is not set: no PostgreSQL server to test against")
    url = fresh_postgres_database(prefix)
    try:
        yield url
    finally:
        _drop_database(str(make_url(url).database))


@pytest.fixture(
    scope="module", params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)]
)
def migrated_db_url(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[str]:
    """A database at the newest schema for the requesting module, on each backend: an SQLite
    file, or a scratch database on the test PostgreSQL (dropped afterwards; skipped where none
    was given). A sync fixture: each test has its own event loop."""
    from app.db.migrate import upgrade_to_head

    name = request.module.__name__.removeprefix("test_")
    if request.param == "sqlite":
        url = f"sqlite+aiosqlite:///{tmp_path_factory.mktemp(name) / 'duplex.db'}"
        asyncio.run(upgrade_to_head(url))
        yield url
        return
    with scratch_postgres_database(f"duplex_test_{name}") as url:
        asyncio.run(upgrade_to_head(url))
        yield url


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def fresh_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """An empty database, never migrated (sync fixture: the test has its own event loop): an
    SQLite file, or a scratch database on the test PostgreSQL named after the module."""
    if request.param == "sqlite":
        yield f"sqlite+aiosqlite:///{tmp_path / 'fresh.db'}"
        return
    module = request.module.__name__.rpartition(".")[2].removeprefix("test_")
    with scratch_postgres_database(f"duplex_test_{module}") as url:
        yield url


async def emptied_engine(database_url: str) -> AsyncEngine:
    """An engine on a migrated database (a module's, shared by its tests) with every table
    emptied, children first."""
    from app.db.models import Base
    from app.db.session import make_engine

    engine = make_engine(database_url)
    async with engine.begin() as connection:
        for table in reversed(Base.metadata.sorted_tables):
            await connection.execute(delete(table))
    return engine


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


def launch_server(tmp: Path, *, database_url: str, env: dict[str, str] | None = None,
                  host: str = "127.0.0.1") -> Server:
    """Start ``duplex serve`` as a real process without waiting for it (see wait_up): several
    servers can then start at once."""
    if QUICK:
        pytest.skip("./test --quick starts no server process (./test runs it)")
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
    return Server(f"http://127.0.0.1:{port}", process, full_env, log)


def wait_up(server: Server, timeout_s: float = 90.0) -> Server:
    """Wait until the server's /healthz answers; stop it and fail if it exits or never does."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if server.process.poll() is not None:
            raise RuntimeError(f"server exited: {server.log.read_text()[-3000:]}")
        try:
            if httpx.get(server.url + "/healthz", timeout=1).status_code == 200:
                return server
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    server.stop()
    raise RuntimeError(f"server did not start: {server.log.read_text()[-3000:]}")


def start_server(tmp: Path, *, database_url: str, env: dict[str, str] | None = None,
                 host: str = "127.0.0.1") -> Server:
    """Start ``duplex serve`` as a real process and wait until /healthz answers."""
    return wait_up(launch_server(tmp, database_url=database_url, env=env, host=host))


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
