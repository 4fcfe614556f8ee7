"""Shared pieces of the slow-system tests (no tests here): a private Redis, `duplex worker`
processes, blocksworld extractions, and reading a job's history straight from the database.
The blocksworld case (task, extractions, repair answer, a domains folder holding only
blocksworld) also serves the other tests that run the service with scripted LLMs.

Real things throughout: a redis-server process, arq workers as `python -m app.cli worker`
subprocesses, `duplex serve`, Fast Downward; only the LLMs are the scripted fake over HTTP.
"""

from __future__ import annotations

import itertools
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import QUICK, ROOT, Server, free_port, start_server

from app.planning.downward.fork_server import CHILD_NAMES

SHARED_REDIS_URL = os.environ.get("DUPLEX_TEST_REDIS_URL")
_WORKER = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw"))
_WORKERS = max(1, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))
SHARED_REDIS_DBS = tuple(range(1 + _WORKER % 15, 16, min(_WORKERS, 15)))
"""The database numbers this process's tests use on the shared test Redis, in turn, each flushed
before use: no two pytest-xdist workers share one, and a service that outlives its test (a
worker still shutting down) is not on the next test's queue."""
_next_db = itertools.count()

JOB_DONE_S = 40.0

# --- blocksworld: b1 on b2 on the table; the goal is the inverse tower ---------------------------

GOOD_EXTRACTION: dict[str, Any] = {
    "objects": [{"name": "b1", "type": "object"}, {"name": "b2", "type": "object"}],
    "init": [
        {"predicate": "on", "args": ["b1", "b2"]},
        {"predicate": "on-table", "args": ["b2"]},
        {"predicate": "clear", "args": ["b1"]},
        {"predicate": "arm-empty", "args": []},
    ],
    "goal": [{"predicate": "on", "args": ["b2", "b1"]}],
}
"""What the task says, whole: the slow LLM's fixed extraction."""

MISSING_ARM_EMPTY: dict[str, Any] = {
    **GOOD_EXTRACTION,
    "init": [f for f in GOOD_EXTRACTION["init"] if f["predicate"] != "arm-empty"],
}
"""The fast extraction that misses a fact: without (arm-empty) no action can ever fire."""

STILL_BROKEN: dict[str, Any] = {
    **MISSING_ARM_EMPTY,
    "init": [f for f in MISSING_ARM_EMPTY["init"] if f["predicate"] != "clear"],
}
"""A different problem from the fast one that is just as unsolvable: with neither (arm-empty)
nor (clear b1) no action can ever fire. About the task's own blocks only (an invented one is
refused before the planner, as ungrounded)."""


TASK = ("Block b1 is on top of block b2, and b2 is on the table; the arm is empty. "
        "Put b2 on top of b1.")
"""The task these extractions answer."""


def task_text(marker: str) -> str:
    """The task, told apart by a marker that the scripted LLMs match on."""
    return f"Job {marker}. {TASK}"


def repair_answer(extraction: dict[str, Any]) -> dict[str, Any]:
    return {"analysis": "the arm-empty fact was missing", "extraction": extraction}


# --- Redis ---------------------------------------------------------------------------------------


@dataclass
class RedisServer:
    """A redis-server process of our own on a fixed port: it can be stopped and started again
    on the same port, as a restarted Redis would be."""

    port: int
    workdir: Path
    process: subprocess.Popen[bytes] | None = None

    @property
    def url(self) -> str:
        return f"redis://127.0.0.1:{self.port}/0"

    def start(self) -> None:
        assert self.process is None or self.process.poll() is not None
        with (self.workdir / "redis.log").open("ab") as out:
            self.process = subprocess.Popen(
                ["redis-server", "--port", str(self.port), "--bind", "127.0.0.1", "--save", "",
                 "--appendonly", "no", "--dir", str(self.workdir)],
                stdout=out, stderr=subprocess.STDOUT,
            )
        wait_for(lambda: _redis_ping(self.url), 10, "redis-server did not start")

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            self.process.wait(timeout=10)


def _redis_client(url: str) -> Any:
    import redis

    return redis.Redis.from_url(url, socket_connect_timeout=1, socket_timeout=2)


def _redis_ping(url: str) -> bool:
    client = _redis_client(url)
    try:
        return bool(client.ping())
    except Exception:
        return False
    finally:
        client.close()


def private_redis(workdir: Path) -> Iterator[RedisServer]:
    if shutil.which("redis-server") is None:
        pytest.skip("redis-server is not installed (apt-get install redis-server)")
    workdir.mkdir(parents=True, exist_ok=True)
    server = RedisServer(port=free_port(), workdir=workdir)
    server.start()
    try:
        yield server
    finally:
        server.stop()


def redis_url_for_tests(workdir: Path) -> Iterator[str]:
    """The shared test Redis (its own database number, flushed) when ./test started one, else a
    private redis-server for as long as the caller holds the iterator."""
    if QUICK:
        pytest.skip("./test --quick runs no Redis")
    if SHARED_REDIS_URL:
        base, _, _ = SHARED_REDIS_URL.rpartition("/")
        url = f"{base}/{SHARED_REDIS_DBS[next(_next_db) % len(SHARED_REDIS_DBS)]}"
        client = _redis_client(url)
        try:
            client.flushdb()
        finally:
            client.close()
        yield url
        return
    yield from (server.url for server in private_redis(workdir))


# --- processes -----------------------------------------------------------------------------------


@dataclass
class Worker:
    process: subprocess.Popen[bytes]
    log: Path

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()

    def kill(self) -> None:
        """SIGKILL: no shutdown hook runs, no lease is released."""
        self.process.kill()
        self.process.wait()

    def output(self) -> str:
        return self.log.read_text(errors="replace")[-4000:]


def start_worker(tmp: Path, *, env: dict[str, str]) -> Worker:
    """Start `duplex worker` (an arq worker) and wait until it polls the queue."""
    if QUICK:
        pytest.skip("./test --quick starts no worker process (./test runs it)")
    log = tmp / f"worker-{uuid.uuid4().hex[:6]}.log"
    full_env = {**os.environ, **env}
    with log.open("wb") as out:
        process = subprocess.Popen([sys.executable, "-m", "app.cli", "worker"], cwd=ROOT,
                                   env=full_env, stdout=out, stderr=subprocess.STDOUT)
    worker = Worker(process, log)

    def started() -> bool:
        if process.poll() is not None:
            raise RuntimeError(f"worker exited: {worker.output()}")
        return "Starting worker" in log.read_text(errors="replace")

    try:
        # As long as a server may take (conftest.wait_up): a worker validates the same library.
        wait_for(started, 90, "the worker did not start")
    except AssertionError:
        worker.stop()  # never left behind to fail a later test with a ResourceWarning
        raise
    return worker


def wait_for(check: Callable[[], Any], seconds: float, message: str, poll_s: float = 0.1) -> Any:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        value = check()
        if value:
            return value
        time.sleep(poll_s)
    raise AssertionError(message)


_PLANNER_CHILDREN = frozenset(CHILD_NAMES.values())


def marked_processes(mark: str, name: str = "downward", *, helpers: bool = False) -> list[int]:
    """Processes whose command line mentions ``name`` and whose environment carries ``mark``:
    the planners that the processes started by these tests started. The warm translator's
    helper (``fork_server.py``, while it starts and while it idles) runs no planner itself and
    lives as long as its service: it is left out unless ``helpers``; the planners it forks
    (``fd-translate``, ``fd-search``) are always found."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes()
            environ = (entry / "environ").read_bytes()
            comm = (entry / "comm").read_bytes().strip()
        except OSError:
            continue
        if not helpers and b"fork_server.py" in cmdline and comm not in _PLANNER_CHILDREN:
            continue
        if name.encode() in cmdline and mark.encode() in environ:
            found.append(int(entry.name))
    return found


# --- the service ---------------------------------------------------------------------------------


@dataclass
class Service:
    """An API server and its workers on one database and one Redis."""

    tmp: Path
    database_path: Path
    env: dict[str, str]
    server: Server
    workers: list[Worker] = field(default_factory=list)

    @property
    def database_url(self) -> str:
        return f"sqlite+aiosqlite:///{self.database_path}"

    def client(self) -> httpx.Client:
        return self.server.client()

    def add_worker(self, **extra: str) -> Worker:
        worker = start_worker(self.tmp, env={**self.env, **extra})
        self.workers.append(worker)
        return worker

    def stop(self) -> None:
        for worker in self.workers:
            worker.stop()
        self.server.stop()


def blocksworld_only(tmp: Path) -> Path:
    """A domains folder holding just the built-in blocksworld (a link, not a copy): these tests
    need no other domain, and the service starts faster when it validates only one."""
    folder = tmp / "domains"
    if not folder.exists():
        folder.mkdir(parents=True)
        (folder / "blocksworld").symlink_to(ROOT / "domains" / "blocksworld",
                                            target_is_directory=True)
    return folder


def service_env(*, mark: str, database_url: str, redis_url: str | None,
                slow_url: str | None, fast_url: str | None, **extra: str) -> dict[str, str]:
    database_path = Path(database_url.removeprefix("sqlite+aiosqlite:///"))
    env = {
        "DATABASE_URL": database_url,
        "DUPLEX_DOMAINS_DIR": str(blocksworld_only(database_path.parent)),
        "DUPLEX_TEST_MARK": mark,
        "DUPLEX_SWEEP_INTERVAL_S": "1",
        "DUPLEX_JOB_LEASE_S": "3",
        "DUPLEX_LLM_MAX_RETRIES": "0",
        "DUPLEX_SLOW_PLANNER_TIME_LIMIT_S": "20",
        "DUPLEX_FAST_PLANNER_TIME_LIMIT_S": "10",
        "DUPLEX_PLANNER_CONCURRENCY": "2",
        "DUPLEX_WORKER_CONCURRENCY": "4",
        "DUPLEX_LOG_LEVEL": "INFO",
        **extra,
    }
    for name, value in (("REDIS_URL", redis_url), ("DUPLEX_SLOW_LLM_BASE_URL", slow_url),
                        ("DUPLEX_FAST_LLM_BASE_URL", fast_url)):
        if value is not None:
            env[name] = value
    return env


def start_service(tmp: Path, env: dict[str, str], *, workers: int = 1) -> Service:
    """The API first (it migrates the SQLite file), then the workers."""
    database_path = Path(env["DATABASE_URL"].removeprefix("sqlite+aiosqlite:///"))
    api_env = dict(env)
    server = start_server(tmp, database_url=env["DATABASE_URL"], env=api_env)
    service = Service(tmp=tmp, database_path=database_path, env=env, server=server)
    try:
        if "REDIS_URL" in env:
            for _ in range(workers):
                service.add_worker()
    except BaseException:
        service.stop()
        raise
    return service


@contextmanager
def running_service(tmp: Path, *, database: str, mark: str, redis_url: str | None,
                    slow_url: str | None, fast_url: str | None, **extra: str) -> Iterator[Service]:
    """A service (see service_env) on a fresh SQLite file ``tmp / database``, stopped when the
    block ends."""
    env = service_env(mark=mark, database_url=f"sqlite+aiosqlite:///{tmp / database}",
                      redis_url=redis_url, slow_url=slow_url, fast_url=fast_url, **extra)
    service = start_service(tmp, env)
    try:
        yield service
    finally:
        service.stop()


def post_plan(client: httpx.Client, marker: str, **options: Any) -> httpx.Response:
    return client.post("/v1/plans", json={"domain": "blocksworld", "task": task_text(marker),
                                          "options": options})


def wait_final(client: httpx.Client, job_id: str, seconds: float = JOB_DONE_S) -> dict[str, Any]:
    def final() -> dict[str, Any] | None:
        body: dict[str, Any] = client.get(f"/v1/jobs/{job_id}").json()
        return body if body["status"] in ("succeeded", "failed", "cancelled") else None

    result: dict[str, Any] = wait_for(final, seconds, f"job {job_id} did not finish", 0.2)
    return result


def attempts(client: httpx.Client, job_id: str) -> list[dict[str, Any]]:
    items: list[dict[str, Any]] = client.get(f"/v1/jobs/{job_id}/attempts").json()["items"]
    return items


def db_rows(database_path: Path, sql: str, *params: Any) -> list[tuple[Any, ...]]:
    """Query the service's SQLite file directly (what is stored, not what the API shows)."""
    connection = sqlite3.connect(database_path, timeout=30)
    try:
        rows = list(connection.execute(sql, params).fetchall())
        connection.commit()  # the one test that plays a second worker writes through here
        return rows
    finally:
        connection.close()
