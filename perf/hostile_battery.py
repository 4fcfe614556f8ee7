"""The hostile battery of issue 27, re-run as a new user would: bad requests against the real service.

Starts ``python -m app.cli serve`` on 127.0.0.1 (a fresh SQLite file, or ``--database-url`` for
PostgreSQL: migrated first; use a scratch database) under ``DUPLEX_AUTH=none`` and the rules
extractor, solves a blocksworld task for a job to report progress on, then sends:

- every request body (plans, progress, solve, validate, domains) with a NUL and a lone
  surrogate put into each string and key in turn, and ``true`` put into each number;
- progress reports that must be refused before anything changes (a spaced name, PDDL in a name,
  600 extra objects, an unknown type, predicate or object, a wrong arity, a step out of range,
  text), each followed by a read of the job, which must be unchanged (status, plan, version);
- ``Host`` headers a rebound page would send, and allowed ones;
- an ``Idempotency-Key`` replayed with each option changed;
- slow clients: ``--connections`` sockets drip-fed a byte a second, half mid-header, half
  mid-body of a declared 100 000-byte ``POST /v1/plans``, under head/body deadlines of
  ``--head-timeout``/``--body-timeout`` seconds; each must be closed within its deadline + 2 s.

Prints one JSON summary: requests by status, the 5xx (must be none), jobs changed by a refused
report (none), slow connections held past their deadline (none), and each expectation missed.

    python perf/hostile_battery.py [--database-url URL] [--connections 40] [--json-only]
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "perf"))

from load import Processes, start_service  # noqa: E402

BLOCKS = ROOT / "domains" / "blocksworld"
SUITE = ROOT.parent / "shared" / "bench" / "llmp" / "blocksworld"
TASK = (SUITE / "p02.nl").read_text(encoding="utf-8")
PROBLEM = (SUITE / "p02.pddl").read_text(encoding="utf-8")
BAD_TEXT = ("\x00", "\ud800")
SLACK_S = 2.0


@dataclass
class Tally:
    statuses: Counter[int] = field(default_factory=Counter)
    server_errors: list[str] = field(default_factory=list)
    missed: list[str] = field(default_factory=list)
    jobs_changed: int = 0
    slow_held_past_deadline: int = 0
    slow_closed: int = 0

    def saw(self, what: str, response: httpx.Response, expected: set[int] | None = None) -> None:
        self.statuses[response.status_code] += 1
        if response.status_code >= 500:
            self.server_errors.append(f"{what}: {response.status_code} {response.text[:200]}")
        elif expected is not None and response.status_code not in expected:
            self.missed.append(f"{what}: {response.status_code}, expected {sorted(expected)}")


def spoiled(value: Any) -> Iterator[Any]:
    """``value`` with one string or key spoiled by each bad character, or one number by ``true``."""
    if isinstance(value, str):
        for bad in BAD_TEXT:
            yield value[:1] + bad + value[1:]
    elif isinstance(value, bool):
        return
    elif isinstance(value, (int, float)):
        yield True
    elif isinstance(value, dict):
        for key, item in value.items():
            for bad in BAD_TEXT:
                yield {**{k: v for k, v in value.items() if k != key}, key + bad: item}
            for worse in spoiled(item):
                yield {**value, key: worse}
    elif isinstance(value, list):
        for i, item in enumerate(value):
            for worse in spoiled(item):
                yield [*value[:i], worse, *value[i + 1:]]


def body_json(body: Any) -> bytes:
    # ensure_ascii keeps a lone surrogate sendable, as ``\\ud800`` (what a hostile client sends).
    return json.dumps(body, ensure_ascii=True).encode()


def battery_env(database_url: str, head_s: float, body_s: float) -> dict[str, str]:
    """The service's environment: no models, no Redis, no key, short deadlines; migrated."""
    env = {**os.environ, "DATABASE_URL": database_url, "DUPLEX_AUTH": "none",
           "DUPLEX_REQUEST_HEAD_TIMEOUT_S": str(head_s), "DUPLEX_REQUEST_BODY_TIMEOUT_S": str(body_s),
           "DUPLEX_RATE_LIMIT_PER_MINUTE": "100000000", "PYTHONPATH": str(ROOT)}
    for name in ("DUPLEX_FAST_LLM_BASE_URL", "DUPLEX_SLOW_LLM_BASE_URL", "REDIS_URL"):
        env.pop(name, None)
    if not database_url.startswith("sqlite"):
        subprocess.run([sys.executable, "-m", "app.cli", "migrate"], cwd=ROOT, env=env, check=True)
    return env


def solved_job(client: httpx.Client) -> dict[str, Any]:
    # Quality first: a job improving its plan changes by itself, and a change must be a refused
    # request's doing to count.
    response = client.post("/v1/plans", json={"domain": "blocksworld", "task": TASK,
                                              "options": {"quality": "first"}})
    job: dict[str, Any] = response.json()
    if response.status_code != 200 or job.get("status") != "succeeded":
        raise SystemExit(f"the battery's own task did not solve: {response.status_code} "
                         f"{response.text[:400]}")
    return job


def snapshot(client: httpx.Client, job_id: str) -> tuple[Any, ...]:
    job = client.get(f"/v1/jobs/{job_id}").json()
    return job["status"], job["plan"], job["version"]


def bodies(job_id: str) -> list[tuple[str, dict[str, Any]]]:
    observation = {"objects": [{"name": "q", "type": "block"}],
                   "init": [{"predicate": "on-table", "args": ["q"]}]}
    return [
        ("/v1/plans", {"domain": "blocksworld", "task": TASK, "observation": observation,
                       "options": {"wait": 0, "time_limit": 5,
                                   "webhook_url": "https://example.com/hook"}}),
        (f"/v1/jobs/{job_id}/progress", {"step": 1, "status": "done", "observation": observation}),
        ("/v1/solve", {"domain": "blocksworld", "problem_pddl": PROBLEM, "config": "lama-first",
                       "time_limit": 5, "quality": "first", "structured": True}),
        ("/v1/validate", {"domain": "blocksworld", "problem_pddl": PROBLEM,
                          "plan": ["(pick-up b1)"]}),
        ("/v1/domains", {"pddl": (BLOCKS / "domain.pddl").read_text(), "id": "mine",
                         "example_problem": PROBLEM}),
    ]


def refused_reports() -> list[dict[str, Any]]:
    def stuffed(objects: list[dict[str, str]], init: list[dict[str, Any]] | None = None
                ) -> dict[str, Any]:
        return {"step": 1, "status": "done", "observation": {"objects": objects, "init": init or []}}
    return [
        stuffed([{"name": "a b", "type": "block"}], [{"predicate": "on-table", "args": ["a b"]}]),
        stuffed([{"name": "x)) (:goal (and))", "type": "block"}]),
        stuffed([{"name": f"x{i}", "type": "block"} for i in range(600)]),
        stuffed([{"name": "q", "type": "dragon"}]),
        stuffed([], [{"predicate": "levitating", "args": ["b1"]}]),
        stuffed([], [{"predicate": "on", "args": ["b1"]}]),
        stuffed([], [{"predicate": "on-table", "args": ["b9"]}]),
        {"step": 99, "status": "done"},
        {"step": 1, "status": "done", "observation": "b1 fell"},
        {"step": 1, "status": "exploded"},
    ]


def run_bodies(client: httpx.Client, tally: Tally, job_id: str) -> None:
    headers = {"Content-Type": "application/json"}
    for path, body in bodies(job_id):
        for bad in spoiled(copy.deepcopy(body)):
            before = snapshot(client, job_id)
            response = client.post(path, content=body_json(bad), headers=headers)
            tally.saw(f"POST {path} spoiled", response, {422})
            if snapshot(client, job_id) != before:
                tally.jobs_changed += 1
                tally.missed.append(f"POST {path} spoiled changed the job")


def run_reports(client: httpx.Client, tally: Tally, job_id: str) -> None:
    for report in refused_reports():
        before = snapshot(client, job_id)
        response = client.post(f"/v1/jobs/{job_id}/progress", json=report)
        tally.saw("progress refused", response, {422})
        if snapshot(client, job_id) != before:
            tally.jobs_changed += 1
            tally.missed.append(f"progress {json.dumps(report)[:80]} changed the job")


def run_hosts(url: str, tally: Tally) -> None:
    port = url.rsplit(":", 1)[1]
    for host in ("evil.example", f"evil.example:{port}", "127.0.0.1.nip.io", "localhost.evil",
                 "[::ffff:7f00:1]x", "0x7f.1", ""):
        for path in ("/v1/jobs", "/dashboard", "/healthz"):
            response = httpx.get(url + path, headers={"Host": host})
            tally.saw(f"GET {path} Host {host!r}", response, {400, 421})
    for host in (f"127.0.0.1:{port}", f"localhost:{port}", f"[::1]:{port}"):
        response = httpx.get(url + "/v1/jobs", headers={"Host": host})
        tally.saw(f"GET /v1/jobs Host {host!r}", response, {200})


def run_idempotency(client: httpx.Client, tally: Tally) -> None:
    first = {"domain": "blocksworld", "task": TASK, "options": {"wait": 0}}
    response = client.post("/v1/plans", json=first, headers={"Idempotency-Key": "battery-1"})
    tally.saw("idempotency first", response, {200, 202})
    changed = [{**first, "options": {"wait": 1}},
               {**first, "options": {"wait": 0, "time_limit": 3}},
               {**first, "options": {"wait": 0, "webhook_url": "https://example.com/other"}},
               {**first, "task": TASK + " Thanks."}]
    for body in changed:
        response = client.post("/v1/plans", json=body, headers={"Idempotency-Key": "battery-1"})
        tally.saw("idempotency replay changed", response, {422})
    response = client.post("/v1/plans", json=first, headers={"Idempotency-Key": "battery-1"})
    tally.saw("idempotency replay same", response, {200, 202})


def run_slow(url: str, tally: Tally, connections: int, head_s: float, body_s: float) -> None:
    port = int(url.rsplit(":", 1)[1])
    heads = [b"GET /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: "]
    body_head = (b"POST /v1/plans HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json"
                 b"\r\nContent-Length: 100000\r\n\r\n{\"task\": \"")
    held: list[float] = []
    lock = threading.Lock()

    def one(mid_body: bool) -> None:
        sock = socket.create_connection(("127.0.0.1", port), timeout=60)
        started = time.monotonic()
        sock.sendall(body_head if mid_body else heads[0])
        if mid_body:
            started = time.monotonic()  # the body's deadline runs from the head's arrival
        limit = (body_s if mid_body else head_s) + SLACK_S
        sock.settimeout(1.0)
        try:
            while time.monotonic() - started < limit + 30:
                try:
                    if sock.recv(4096) == b"":
                        break
                except TimeoutError:
                    sock.sendall(b"x")  # one byte a second, forever
                except OSError:
                    break
        except OSError:
            pass
        finally:
            sock.close()
        with lock:
            held.append(time.monotonic() - started - limit)

    threads = [threading.Thread(target=one, args=(i % 2 == 1,)) for i in range(connections)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    tally.slow_closed = len(held)
    tally.slow_held_past_deadline = sum(1 for over in held if over > 0)
    if tally.slow_held_past_deadline:
        tally.missed.append(f"{tally.slow_held_past_deadline} slow connections held past "
                            f"their deadline (worst +{max(held):.1f} s)")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--database-url", help="default: a fresh SQLite file")
    p.add_argument("--connections", type=int, default=40, help="slow clients")
    p.add_argument("--head-timeout", type=float, default=3.0)
    p.add_argument("--body-timeout", type=float, default=5.0)
    args = p.parse_args()
    tally = Tally()
    with tempfile.TemporaryDirectory(prefix="duplex-battery-") as folder:
        tmp = Path(folder)
        database_url = args.database_url or f"sqlite+aiosqlite:///{tmp / 'duplex.db'}"
        procs = Processes()
        url, _ = start_service(tmp, battery_env(database_url, args.head_timeout,
                                                args.body_timeout), 0, procs)
        (_, process), = procs.started
        started = time.monotonic()
        try:
            with httpx.Client(base_url=url, timeout=60) as client:
                job = solved_job(client)
                run_bodies(client, tally, job["id"])
                run_reports(client, tally, job["id"])
                run_hosts(url, tally)
                run_idempotency(client, tally)
            run_slow(url, tally, args.connections, args.head_timeout, args.body_timeout)
            alive = process.poll() is None
        finally:
            procs.stop()
    print(json.dumps({
        "backend": database_url.split(":", 1)[0], "requests": sum(tally.statuses.values()),
        "by_status": dict(sorted(tally.statuses.items())), "server_errors": tally.server_errors,
        "jobs_changed_by_refused_requests": tally.jobs_changed,
        "slow_connections": tally.slow_closed, "held_past_deadline": tally.slow_held_past_deadline,
        "service_alive_at_end": alive, "missed": tally.missed,
        "seconds": round(time.monotonic() - started, 1)}, indent=2))
    return 0 if not (tally.server_errors or tally.missed or not alive) else 1


if __name__ == "__main__":
    raise SystemExit(main())
