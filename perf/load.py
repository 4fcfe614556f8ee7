"""Load test: the real service as processes, driven over loopback with bounded concurrency.

Starts ``python -m app.cli serve`` on 127.0.0.1 (SQLite in a temp folder by default; with
``--postgres URL --redis URL --workers N`` a fresh database on that PostgreSQL, arq on that Redis
and N ``duplex worker`` processes) and, for the ``plans`` scenario, ``tests/fakes/fake_llm.py`` as the
fast model answering each task with its ground-truth extraction after ``--llm-delay`` seconds.
Then, per scenario, ``--concurrency`` clients send requests back to back for ``--duration``
seconds:

- ``solve``: ``POST /v1/solve`` with the ground-truth problems of ``--domains`` (p01-p10 each);
- ``plans``: ``POST /v1/plans`` with the task texts, while ``--pollers`` clients poll the jobs
  created so far (``GET /v1/jobs/{id}`` with ``If-None-Match``).

Reported per scenario: throughput, latency percentiles, errors (any status other than 2xx/304,
or a transport error), lost jobs (a created job that is not retrievable in a final state once
the load stops; the jobs table's row count is compared with the ids the clients saw), and the
service's own overhead: end-to-end time minus the planner time the response reports (and, for
``/v1/plans``, minus the LLM delay). Above the planner slots (the cores) a request also waits
for a slot, which shows up as overhead: measure overhead at ``--concurrency 2``, throughput
higher. For comparison, ``app.planning.downward.solve.solve`` alone on the same problems from 2 threads.
The clients time their requests with the lean HTTP/1.1 client of ``lean_http.py`` (each with a
keep-alive connection of its own), so that the overhead is the service's and not the client
library's; ``--http-client httpx`` measures through httpx instead.

Where the plans overhead goes: ``--trace DIR`` times each step of every ``POST /v1/plans``
inside the server (``perf/phase_trace``, ``perf/phases.py``) and adds the median of each
phase to the report; ``--profile DIR`` samples the server with py-spy instead.

    python perf/load.py [--scenario solve plans] [--duration 30] [--concurrency 8] [--json]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import itertools
import json
import os
import platform
import random
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from collections import Counter
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lean_http import Connection, HttpxConnection, Reply, Requester, TransportError  # noqa: E402
from phases import FILE_NAME, phase_report, phase_table, read_lines, trace_env  # noqa: E402

from app.config import BUILTIN_DOMAINS_DIR  # noqa: E402  (after the path insert)
from app.llm.client import LLMClient, LLMConfig  # noqa: E402
from app.pipeline.prompts import extraction_messages  # noqa: E402
from app.planning import (  # noqa: E402
    Extraction,
    Outcome,
    SolverLimits,
    check_extraction,
    prepare,
    solve,
    to_problem_pddl,
)
from app.planning.domains import extraction_schema, load_domain_dir  # noqa: E402
from app.planning.model import parse_task  # noqa: E402

BENCH = ROOT.parent / "shared" / "bench"
SUITES = {"blocksworld": BENCH / "llmp" / "blocksworld", "grippers": BENCH / "llmp" / "grippers"}
PROBLEMS = tuple(f"p{i:02d}" for i in range(1, 11))
HOST = "127.0.0.1"
# The service's defaults for the fast path; the raw baseline uses the same.
PLANNER_LIMITS = SolverLimits(time_limit_s=10.0, memory_limit_mb=2048)
FINAL = frozenset({"succeeded", "failed", "cancelled"})
# How long, after the load stops, a job may take to reach a final state before it counts as lost:
# a fast-path failure goes to the slow system, which has no LLM here and gives up quickly.
SETTLE_S = 60.0
STARTUP_S = 90.0
# The service limits each API key (here: the anonymous loopback client) to 600 requests a
# minute by default; one load client would hit that in seconds and measure 429s, not the service.
RATE_LIMIT = "100000000"
TARGET_OVERHEAD_MS = 10.0
"""The service's own time a request may add, p50 (the warm-translator issue's target)."""
TARGET_RATIO = 0.8


@dataclass(frozen=True)
class Item:
    """One task of the workload: its ground-truth problem, its text, and its extraction."""

    domain_id: str
    name: str
    problem_pddl: str
    task: str
    extraction: dict[str, Any]


def load_items(domains: Sequence[str]) -> list[Item]:
    """The p01-p10 tasks of each suite whose goal does not already hold; raises ValueError
    when a task text could not be told apart from another by the fake LLM (its rules match on a
    substring)."""
    items = []
    for domain in domains:
        folder = SUITES[domain]
        domain_text = (folder / "domain.pddl").read_text(encoding="utf-8")
        for name in PROBLEMS:
            problem = (folder / f"{name}.pddl").read_text(encoding="utf-8")
            parsed = parse_task(domain_text, problem)
            facts = Extraction.from_problem(parsed.problem)
            extraction = facts.to_json()
            task = (folder / f"{name}.nl").read_text(encoding="utf-8").strip()
            if facts.goal_holds_initially():
                # A goal that already holds is answered with the empty plan and no planner
                # run (blocksworld p01): not a request whose planner overhead can be timed.
                continue
            items.append(Item(domain, name, problem, task, extraction))
    for a, b in itertools.permutations(items, 2):
        if a.task in b.task:
            raise ValueError(f"task {a.domain_id}/{a.name} is part of {b.domain_id}/{b.name}")
    return items


# --- processes ---------------------------------------------------------------------------------


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


@dataclass
class Processes:
    """Every process this run started, stopped in reverse order."""

    started: list[tuple[str, subprocess.Popen[bytes]]] = field(default_factory=list)

    def add(self, name: str, process: subprocess.Popen[bytes]) -> None:
        self.started.append((name, process))

    def stop(self) -> None:
        for _, process in reversed(self.started):
            if process.poll() is None:
                process.terminate()
                try:
                    process.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
        self.started.clear()


def start_fake_llm(tmp: Path, items: Sequence[Item], delay_s: float, procs: Processes) -> str:
    """Start tests/fakes/fake_llm.py answering each task with its extraction; return its base URL."""
    script = {"rules": [{"match": item.task, "answer": {"json": item.extraction, "delay_s": delay_s}}
                        for item in items]}
    path = tmp / "fake_llm_script.json"
    path.write_text(json.dumps(script), encoding="utf-8")
    process = subprocess.Popen(
        [sys.executable, str(ROOT / "tests" / "fakes" / "fake_llm.py"), "--port", "0", "--script", str(path),
         "--max-recorded", "10"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=(tmp / "fake_llm.log").open("wb"),
    )
    procs.add("fake_llm", process)
    assert process.stdout is not None
    line = process.stdout.readline().decode().strip()
    if not line.startswith("listening on "):
        raise RuntimeError(f"fake LLM did not start: {line!r}")
    return line.removeprefix("listening on ")


def domains_subset(tmp: Path, domains: Sequence[str]) -> Path:
    """A domains folder holding only the built-in domains the workload uses (links).

    Requests resolve a built-in domain by id either way; the server validates every domain of its
    folder at startup, so this keeps startup short and the run independent of the others."""
    folder = tmp / "domains"
    folder.mkdir()
    for domain in domains:
        (folder / domain).symlink_to(BUILTIN_DOMAINS_DIR / domain, target_is_directory=True)
    return folder


def _service_env(database_url: str, redis_url: str | None, llm_url: str | None,
                 domains_dir: Path) -> dict[str, str]:
    env = {**os.environ, "DATABASE_URL": database_url, "DUPLEX_RATE_LIMIT_PER_MINUTE": RATE_LIMIT,
           "DUPLEX_DOMAINS_DIR": str(domains_dir)}
    env.pop("REDIS_URL", None)
    for name in ("DUPLEX_FAST_LLM_BASE_URL", "DUPLEX_SLOW_LLM_BASE_URL"):
        env.pop(name, None)
    if redis_url:
        env["REDIS_URL"] = redis_url
    if llm_url:
        env |= {"DUPLEX_FAST_LLM_BASE_URL": llm_url, "DUPLEX_FAST_LLM_MODEL": "fake"}
    return env


def start_service(tmp: Path, env: dict[str, str], workers: int, procs: Processes
                  ) -> tuple[str, int]:
    """Start the workers and the API; return the API's URL and pid once /healthz answers."""
    for n in range(workers):
        procs.add(f"worker{n}", subprocess.Popen(
            [sys.executable, "-m", "app.cli", "worker"], cwd=ROOT, env=env,
            stdout=(tmp / f"worker{n}.log").open("wb"), stderr=subprocess.STDOUT))
    port = _free_port()
    log = tmp / "server.log"
    process = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "serve", "--host", HOST, "--port", str(port)],
        cwd=ROOT, env=env, stdout=log.open("wb"), stderr=subprocess.STDOUT)
    procs.add("server", process)
    url = f"http://{HOST}:{port}"
    deadline = time.monotonic() + STARTUP_S
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"server exited: {log.read_text()[-3000:]}")
        with contextlib.suppress(httpx.HTTPError):
            if httpx.get(url + "/healthz", timeout=1).status_code == 200:
                return url, process.pid
        time.sleep(0.2)
    raise RuntimeError(f"server did not start: {log.read_text()[-3000:]}")


@contextlib.contextmanager
def profiling(folder: Path | None, scenario: str, pid: int, *, gil: bool = False
              ) -> Iterator[None]:
    """Sample the server ``pid`` with py-spy while the block runs: every thread, idle or not
    (where requests wait), or with ``gil`` only the thread holding the GIL (where the
    server's Python CPU goes)."""
    if folder is None:
        yield
        return
    spy = shutil.which("py-spy") or str(Path(sys.executable).with_name("py-spy"))
    folder.mkdir(parents=True, exist_ok=True)
    mode = ["--gil"] if gil else ["--idle", "--nonblocking"]
    process = subprocess.Popen(
        [spy, "record", "--pid", str(pid), "--rate", "250", "--format", "raw", *mode,
         "--output", str(folder / f"{scenario}.txt")],
        stdout=subprocess.DEVNULL, stderr=(folder / f"{scenario}.py-spy.log").open("wb"))
    try:
        yield
    finally:
        # SIGINT makes py-spy write what it has sampled and exit.
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _pg_dsn(url: str) -> str:
    return url.replace("postgresql+asyncpg://", "postgresql://")


async def _pg_execute(url: str, statement: str) -> None:
    import asyncpg  # type: ignore[import-untyped]

    conn = await asyncpg.connect(_pg_dsn(url))
    try:
        await conn.execute(statement)
    finally:
        await conn.close()


@contextlib.contextmanager
def fresh_postgres(url: str, keep: bool) -> Iterator[str]:
    """A new empty database on the PostgreSQL at ``url``, migrated; dropped afterwards."""
    name = f"load_{uuid.uuid4().hex[:12]}"
    asyncio.run(_pg_execute(url, f'CREATE DATABASE "{name}"'))
    base, _, _ = url.rpartition("/")
    db_url = f"{base}/{name}"
    try:
        subprocess.run([sys.executable, "-m", "app.cli", "migrate"], cwd=ROOT, check=True,
                       env={**os.environ, "DATABASE_URL": db_url}, capture_output=True)
        yield db_url
    finally:
        if not keep:
            asyncio.run(_pg_execute(url, f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))


async def count_job_rows(database_url: str) -> int:
    """Rows in the jobs table, read by a connection of our own (not through the API)."""
    from sqlalchemy import text
    from sqlalchemy.ext.asyncio import create_async_engine

    engine = create_async_engine(database_url)
    try:
        async with engine.connect() as conn:
            return int((await conn.execute(text("SELECT count(*) FROM jobs"))).scalar_one())
    finally:
        await engine.dispose()


# --- measuring ---------------------------------------------------------------------------------


def _percentile(values: Sequence[float], q: float) -> float | None:
    """Linear-interpolated percentile ``q`` (0-100), None when there are no values."""
    if not values:
        return None
    ordered = sorted(values)
    rank = (len(ordered) - 1) * q / 100
    low = int(rank)
    high = min(low + 1, len(ordered) - 1)
    return ordered[low] + (ordered[high] - ordered[low]) * (rank - low)


def _ms(value: float | None) -> float | None:
    return None if value is None else round(value * 1000, 2)


@dataclass
class Recorder:
    """What one kind of request saw."""

    latencies: list[float] = field(default_factory=list)
    overheads: list[float] = field(default_factory=list)
    statuses: Counter[str] = field(default_factory=Counter)
    errors: int = 0
    error_examples: list[str] = field(default_factory=list)
    not_succeeded: int = 0
    """2xx answers whose content is not a success: unsolved, or a plan job not succeeded."""
    parts: dict[str, list[float]] = field(default_factory=dict)
    """Where a /v1/plans request's time went, per part (see ``_plan_parts``)."""

    def error(self, what: str) -> None:
        self.errors += 1
        self.statuses[what.split(":")[0]] += 1
        if len(self.error_examples) < 5:
            self.error_examples.append(what[:300])

    def summary(self, wall_s: float) -> dict[str, Any]:
        n = len(self.latencies)
        return {
            "requests": n + self.errors,
            "ok": n,
            "throughput_per_s": round(n / wall_s, 2) if wall_s > 0 else None,
            "latency_ms": {f"p{q}": _ms(_percentile(self.latencies, q)) for q in (50, 95, 99)},
            "overhead_ms": ({f"p{q}": _ms(_percentile(self.overheads, q)) for q in (50, 95, 99)}
                            | {"mean": _ms(statistics.fmean(self.overheads))}
                            if self.overheads else None),
            "statuses": dict(self.statuses),
            "errors": self.errors,
            "error_examples": self.error_examples,
            "not_succeeded": self.not_succeeded,
            **({"overhead_parts_ms_p50": {k: _ms(_percentile(v, 50)) for k, v in self.parts.items()}}
               if self.parts else {}),
        }


@dataclass
class JobBook:
    """The job ids the clients were given, with the last ETag seen of each."""

    etags: dict[str, str] = field(default_factory=dict)
    ids: list[str] = field(default_factory=list)

    def add(self, job_id: str, tag: str) -> None:
        if job_id not in self.etags:
            self.ids.append(job_id)
        self.etags[job_id] = tag


async def _timed_post(client: Requester, path: str, body: dict[str, Any],
                      ok: tuple[int, ...], rec: Recorder) -> tuple[Reply, float] | None:
    """POST and time it; a transport error or a status not in ``ok`` is recorded (None)."""
    started = time.perf_counter()
    try:
        response = await client.request("POST", path, json_body=body)
    except TransportError as exc:
        rec.error(f"transport: {exc}")
        return None
    elapsed = time.perf_counter() - started
    if response.status_code not in ok:
        rec.error(f"{response.status_code}: {response.text}")
        return None
    return response, elapsed


async def _solve_client(client: Requester, items: Sequence[Item], order: Iterator[int],
                        deadline: float, rec: Recorder) -> None:
    while time.monotonic() < deadline:
        item = items[next(order) % len(items)]
        sent = await _timed_post(client, "/v1/solve", {"domain": item.domain_id,
                                                       "problem_pddl": item.problem_pddl},
                                 (200,), rec)
        if sent is None:
            continue
        response, elapsed = sent
        body = response.json()
        rec.latencies.append(elapsed)
        rec.overheads.append(elapsed - float(body["planner_time_s"]))
        if body["status"] != Outcome.SOLVED:
            rec.not_succeeded += 1


async def _plans_client(client: Requester, items: Sequence[Item], order: Iterator[int],
                        deadline: float, rec: Recorder, jobs: JobBook, llm_delay_s: float) -> None:
    while time.monotonic() < deadline:
        item = items[next(order) % len(items)]
        sent = await _timed_post(client, "/v1/plans", {"domain": item.domain_id,
                                                       "task": item.task}, (200, 202), rec)
        if sent is None:
            continue
        response, elapsed = sent
        body = response.json()
        jobs.add(body["id"], response.headers.get("etag", ""))
        rec.statuses[str(response.status_code)] += 1
        rec.latencies.append(elapsed)
        if response.status_code == 202 or body["status"] != "succeeded":
            rec.not_succeeded += 1
            continue
        timings = {k: float(v) for k, v in body["fast"]["timings"].items()}
        rec.overheads.append(elapsed - llm_delay_s - timings.get("planner_s", 0.0))
        for part, value in _plan_parts(elapsed, timings, llm_delay_s).items():
            rec.parts.setdefault(part, []).append(value)


def _plan_parts(elapsed: float, timings: dict[str, float], llm_delay_s: float) -> dict[str, float]:
    """Split a /v1/plans overhead by the fast path's own timings: the LLM call beyond its delay
    (client, HTTP, the fake's own work), Level 1, validation, and the rest (HTTP in and out,
    database writes and reads, the mapper, waiting for a planner slot)."""
    pipeline = sum(timings.get(k, 0.0) for k in ("extract_s", "check_s", "planner_s", "validate_s"))
    return {"llm_call_beyond_delay": timings.get("extract_s", 0.0) - llm_delay_s,
            "check": timings.get("check_s", 0.0), "validate": timings.get("validate_s", 0.0),
            "outside_pipeline": elapsed - pipeline}


async def _poller(client: Requester, jobs: JobBook, deadline: float, rec: Recorder,
                  interval_s: float, rng: random.Random) -> None:
    while time.monotonic() < deadline:
        if not jobs.ids:
            await asyncio.sleep(0.01)
            continue
        job_id = rng.choice(jobs.ids)
        started = time.perf_counter()
        try:
            response = await client.request("GET", f"/v1/jobs/{job_id}",
                                            headers={"If-None-Match": jobs.etags[job_id]})
        except TransportError as exc:
            rec.error(f"transport: {exc}")
            continue
        elapsed = time.perf_counter() - started
        if response.status_code == 200:
            jobs.add(job_id, response.headers.get("etag", ""))
        elif response.status_code != 304:
            rec.error(f"{response.status_code}: {response.text}")
            continue
        rec.statuses[str(response.status_code)] += 1
        rec.latencies.append(elapsed)
        await asyncio.sleep(interval_s)


async def _final_state(client: httpx.AsyncClient, job_id: str, deadline: float) -> str:
    """The job's final status, or why it is lost: ``missing`` (not retrievable) or its status."""
    status = "missing"
    while True:
        try:
            response = await client.get(f"/v1/jobs/{job_id}")
        except httpx.HTTPError:
            response = None
        if response is not None and response.status_code == 200:
            status = str(response.json()["status"])
            if status in FINAL:
                return status
        if time.monotonic() > deadline:
            return status
        await asyncio.sleep(0.5)


async def check_jobs(client: httpx.AsyncClient, jobs: JobBook, database_url: str,
                     rows_before: int) -> dict[str, Any]:
    """Every job id handed out must be retrievable and end in a final state; count rows."""
    deadline = time.monotonic() + SETTLE_S
    gate = asyncio.Semaphore(8)

    async def one(job_id: str) -> str:
        async with gate:
            return await _final_state(client, job_id, deadline)

    states = await asyncio.gather(*(one(j) for j in jobs.ids))
    finals = Counter(states)
    rows = await count_job_rows(database_url) - rows_before
    lost = sum(n for s, n in finals.items() if s not in FINAL)
    return {"created": len(jobs.ids), "final_states": dict(finals), "lost": lost,
            "new_rows": rows, "rows_match": rows == len(jobs.ids)}


def _requester(kind: str, url: str, client: httpx.AsyncClient) -> Requester:
    if kind == "httpx":
        return HttpxConnection(client)
    address = httpx.URL(url)
    return Connection(address.host, address.port or 80)


async def run_scenario(url: str, scenario: str, items: Sequence[Item], args: argparse.Namespace,
                       database_url: str) -> dict[str, Any]:
    """Drive one scenario for ``args.duration`` seconds and check its jobs afterwards."""
    limits = httpx.Limits(max_connections=args.concurrency + args.pollers + 8,
                          max_keepalive_connections=args.concurrency + args.pollers + 8)
    async with httpx.AsyncClient(base_url=url, timeout=120.0, limits=limits) as client:
        rows_before = await count_job_rows(database_url)
        order = itertools.count()
        rec, polls, jobs = Recorder(), Recorder(), JobBook()
        # Each client task has a connection of its own (a lean one, or the shared httpx
        # client's), as each of the service's clients would.
        connections = [_requester(args.http_client, url, client)
                       for _ in range(args.concurrency + args.pollers)]
        started = time.perf_counter()
        deadline = time.monotonic() + args.duration
        tasks = []
        for connection in connections[:args.concurrency]:
            if scenario == "solve":
                tasks.append(_solve_client(connection, items, order, deadline, rec))
            else:
                tasks.append(_plans_client(connection, items, order, deadline, rec, jobs,
                                           args.llm_delay))
        if scenario == "plans":
            rng = random.Random(0)
            tasks += [_poller(connection, jobs, deadline, polls, args.poll_interval, rng)
                      for connection in connections[args.concurrency:]]
        try:
            await asyncio.gather(*tasks)
        finally:
            for connection in connections:
                await connection.close()
        wall = time.perf_counter() - started
        result: dict[str, Any] = {"scenario": scenario, "concurrency": args.concurrency,
                                  "wall_s": round(wall, 2), **rec.summary(wall)}
        if scenario == "plans":
            result["llm_delay_s"] = args.llm_delay
            result["pollers"] = {"count": args.pollers, "interval_s": args.poll_interval,
                                 **polls.summary(wall)}
        result["jobs"] = await check_jobs(client, jobs, database_url, rows_before)
        return result


def raw_planner(items: Sequence[Item], duration_s: float, threads: int) -> dict[str, Any]:
    """``solve`` alone on the same problems, as the service prepares them, from ``threads``."""
    # Only the domains in use, as the server under test has them (see ``domains_subset``).
    specs = {d: load_domain_dir(BUILTIN_DOMAINS_DIR / d) for d in {i.domain_id for i in items}}
    prepared = [prepare(spec=specs[i.domain_id], domain_text=None, problem_text=i.problem_pddl)
                for i in items]
    order = itertools.count()
    deadline = time.monotonic() + duration_s
    times: list[float] = []
    unsolved = 0

    def run() -> None:
        nonlocal unsolved
        while time.monotonic() < deadline:
            p = prepared[next(order) % len(prepared)]
            result = solve(p.domain_text, p.problem_text, config=p.default_config,
                           limits=PLANNER_LIMITS)
            times.append(result.planner_time_s)
            unsolved += result.outcome is not Outcome.SOLVED

    started = time.perf_counter()
    with ThreadPoolExecutor(threads) as pool:
        for future in [pool.submit(run) for _ in range(threads)]:
            future.result()
    wall = time.perf_counter() - started
    return {"threads": threads, "runs": len(times), "wall_s": round(wall, 2),
            "throughput_per_s": round(len(times) / wall, 2), "unsolved": unsolved,
            "planner_ms": {f"p{q}": _ms(_percentile(times, q)) for q in (50, 95, 99)}}


async def llm_floor(llm_url: str, items: Sequence[Item], delay_s: float, rounds: int = 30
                    ) -> float:
    """Milliseconds, median, that one chat completion to the fake takes beyond its delay when
    this process calls it directly with the service's own LLM client: the fake's work, HTTP,
    and the wake-ups after each wait. The plans overhead includes this floor."""
    spec = load_domain_dir(BUILTIN_DOMAINS_DIR / items[0].domain_id)
    messages = extraction_messages(spec, items[0].task, observation_text=None, known=None)
    schema = extraction_schema(spec.model)
    async with httpx.AsyncClient() as http:
        client = LLMClient(LLMConfig(base_url=llm_url, model="fake"), http)
        times = []
        for _ in range(rounds):
            record = await client.complete_json(messages, schema=schema)
            if record.parsed is None:
                raise RuntimeError(f"the fake LLM did not answer: {record.error}")
            times.append((record.latency_s or 0.0) - delay_s)
    return round(statistics.median(times) * 1000, 2)


def cpu_reference(items: Sequence[Item], rounds: int = 200) -> float:
    """Milliseconds, median, for Level 1 and the mapper on the first task: pure Python of the
    request path, so a number to compare runs by. This machine's speed drifts by a third
    within an hour (other tenants on its host); overheads scale with it."""
    spec = load_domain_dir(BUILTIN_DOMAINS_DIR / items[0].domain_id)
    times = []
    for _ in range(rounds):
        started = time.perf_counter()
        to_problem_pddl(spec.model, check_extraction(spec.model, items[0].extraction).extraction)
        times.append(time.perf_counter() - started)
    return round(statistics.median(times) * 1000, 3)


# --- reporting ---------------------------------------------------------------------------------


def targets(report: dict[str, Any]) -> dict[str, Any]:
    """The issue's targets, each with the measured value and whether it is met."""
    out: dict[str, Any] = {}
    scenarios = report["scenarios"]
    errors = sum(s["errors"] + s.get("pollers", {}).get("errors", 0) for s in scenarios.values())
    lost = sum(s["jobs"]["lost"] for s in scenarios.values())
    out["zero_errors"] = {"value": errors, "met": errors == 0}
    out["zero_lost_jobs"] = {"value": lost, "met": lost == 0}
    for name in ("solve", "plans"):
        overhead = (scenarios.get(name) or {}).get("overhead_ms")
        if overhead:
            out[f"{name}_overhead_p50_ms"] = {"value": overhead["p50"], "target": TARGET_OVERHEAD_MS,
                                              "met": overhead["p50"] <= TARGET_OVERHEAD_MS}
    ratio = report.get("solve_vs_raw")
    if ratio is not None:
        out["solve_vs_raw"] = {"value": ratio, "target": TARGET_RATIO, "met": ratio >= TARGET_RATIO}
    return out


def _cell(value: Any) -> str:
    return "-" if value is None else str(value)


def table(report: dict[str, Any]) -> str:
    rows = [("scenario", "conc", "ok", "req/s", "p50 ms", "p95 ms", "p99 ms", "errors",
             "not ok", "jobs", "lost", "overhead p50/p95 ms")]
    for s in report["scenarios"].values():
        lat, over, jobs = s["latency_ms"], s["overhead_ms"] or {}, s["jobs"]
        rows.append((s["scenario"], str(s["concurrency"]), str(s["ok"]),
                     _cell(s["throughput_per_s"]), _cell(lat["p50"]), _cell(lat["p95"]),
                     _cell(lat["p99"]), str(s["errors"]), str(s["not_succeeded"]),
                     f"{jobs['created']}/{jobs['new_rows']} rows", str(jobs["lost"]),
                     f"{_cell(over.get('p50'))}/{_cell(over.get('p95'))}"))
        if "pollers" in s:
            p = s["pollers"]
            lat = p["latency_ms"]
            rows.append(("  poll", str(p["count"]), str(p["ok"]), _cell(p["throughput_per_s"]),
                         _cell(lat["p50"]), _cell(lat["p95"]), _cell(lat["p99"]),
                         str(p["errors"]), "-", f"304: {p['statuses'].get('304', 0)}", "-", "-"))
    raw = report.get("raw")
    if raw:
        lat = raw["planner_ms"]
        rows.append((f"raw solve()x{raw['threads']}", str(raw["threads"]), str(raw["runs"]),
                     _cell(raw["throughput_per_s"]), _cell(lat["p50"]), _cell(lat["p95"]),
                     _cell(lat["p99"]), "-", str(raw["unsolved"]), "-", "-", "-"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    if report.get("solve_vs_raw") is not None:
        lines.append(f"/v1/solve throughput / raw planner throughput: {report['solve_vs_raw']}")
    lines.append(f"cpu reference (Level 1 + mapper, one task): {report['cpu_reference_ms']} ms")
    if "llm_floor_beyond_delay_ms" in report:
        lines.append("LLM call to the fake alone, beyond its delay (in the plans overhead): "
                     f"{report['llm_floor_beyond_delay_ms']} ms")
    for name, t in report["targets"].items():
        lines.append(f"target {name}: {t['value']} -> {'met' if t['met'] else 'MISSED'}")
    if "phases" in report:
        lines.append(phase_table(report["phases"]))
    return "\n".join(lines)


# --- main --------------------------------------------------------------------------------------


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    p.add_argument("--scenario", nargs="+", choices=("solve", "plans"), default=["solve", "plans"])
    p.add_argument("--duration", type=float, default=30.0, help="seconds of load per scenario")
    p.add_argument("--concurrency", type=int, default=8, help="clients sending back to back")
    p.add_argument("--pollers", type=int, default=2, help="job pollers during 'plans'")
    p.add_argument("--poll-interval", type=float, default=0.05, help="seconds between polls")
    p.add_argument("--llm-delay", type=float, default=0.2, help="the fake LLM's answer delay")
    p.add_argument("--domains", nargs="+", choices=tuple(SUITES), default=list(SUITES))
    p.add_argument("--raw-duration", type=float, default=None,
                   help="seconds of raw planner runs (default: --duration; 0 skips them)")
    p.add_argument("--raw-threads", type=int, default=2)
    p.add_argument("--postgres", metavar="URL", help="postgresql+asyncpg://... (a fresh database "
                   "is created there, migrated, and dropped afterwards)")
    p.add_argument("--redis", metavar="URL", help="arq queue on this Redis (with --postgres)")
    p.add_argument("--workers", type=int, default=0, help="'duplex worker' processes (with --redis)")
    p.add_argument("--keep-db", action="store_true", help="keep the database afterwards")
    p.add_argument("--http-client", choices=("lean", "httpx"), default="lean",
                   help="the timed requests' client: 'lean' (perf/lean_http.py) costs the "
                   "measurement least; 'httpx' as before, for comparison")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--profile", metavar="DIR", type=Path,
                   help="record the server with py-spy during each scenario (DIR/<scenario>.txt, "
                   "collapsed stacks; needs 'pip install py-spy')")
    p.add_argument("--profile-gil", action="store_true",
                   help="with --profile: sample only the thread holding the GIL (CPU, not waits)")
    p.add_argument("--trace", metavar="DIR", type=Path,
                   help="time the phases of each POST /v1/plans inside the server "
                   "(perf/phase_trace; DIR/plans.jsonl) and report their medians")
    args = p.parse_args(argv)
    if args.workers and not args.redis:
        p.error("--workers needs --redis")
    if args.redis and not args.postgres:
        p.error("--redis needs --postgres (workers in other processes cannot share SQLite here)")
    if args.concurrency < 1 or args.duration <= 0:
        p.error("--concurrency must be >= 1 and --duration > 0")
    return args


def run(args: argparse.Namespace) -> dict[str, Any]:
    items = load_items(args.domains)
    tmp = Path(tempfile.mkdtemp(prefix="duplex-load-"))
    procs = Processes()
    report: dict[str, Any] = {
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                    "python": platform.python_version()},
        "backend": "postgres+redis" if args.redis else ("postgres" if args.postgres else "sqlite"),
        "workers": args.workers, "domains": args.domains, "tasks": len(items),
        "http_client": args.http_client,
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "cpu_reference_ms": cpu_reference(items),
    }
    try:
        with contextlib.ExitStack() as stack:
            if args.postgres:
                database_url = stack.enter_context(fresh_postgres(args.postgres, args.keep_db))
            else:
                database_url = f"sqlite+aiosqlite:///{tmp / 'duplex.db'}"
            llm_url = (start_fake_llm(tmp, items, args.llm_delay, procs)
                       if "plans" in args.scenario else None)
            if llm_url is not None:
                report["llm_floor_beyond_delay_ms"] = asyncio.run(
                    llm_floor(llm_url, items, args.llm_delay))
            stack.callback(procs.stop)
            env = _service_env(database_url, args.redis, llm_url,
                               domains_subset(tmp, args.domains))
            if args.trace is not None:
                env = trace_env(env, args.trace)
            url, server_pid = start_service(tmp, env, args.workers, procs)
            report["scenarios"] = {}
            for name in args.scenario:
                with profiling(args.profile, name, server_pid, gil=args.profile_gil):
                    report["scenarios"][name] = asyncio.run(
                        run_scenario(url, name, items, args, database_url))
        raw_s = args.duration if args.raw_duration is None else args.raw_duration
        if raw_s > 0:
            report["raw"] = raw_planner(items, raw_s, args.raw_threads)
            solve_stats = report["scenarios"].get("solve")
            if solve_stats and solve_stats["throughput_per_s"]:
                report["solve_vs_raw"] = round(
                    solve_stats["throughput_per_s"] / report["raw"]["throughput_per_s"], 3)
        if args.trace is not None and "plans" in args.scenario:
            report["phases"] = phase_report(read_lines(args.trace / FILE_NAME), args.llm_delay)
        report["targets"] = targets(report)
    finally:
        procs.stop()
        shutil.rmtree(tmp, ignore_errors=True)
    return report


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    report = run(args)
    print(json.dumps(report, indent=2) if args.json else table(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
