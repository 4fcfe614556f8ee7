"""(Whole: one benchmark run, its five ways and its report.)

Solve at the speed of the planner: ``solve()`` and ``POST /v1/solve`` against the floor.

In one run, interleaved (each round rotates the order of the ways), on each task:

- floor: Fast Downward's translator run in a fork of this process, which imported it once (so
  no interpreter start, no imports, no state kept between runs), then the search binary;
- ``solve()``: ``app.planning.downward.solve.solve`` as the service calls it (warm translator);
- ``solve()`` cold: the same with the warm translator off (every component a fresh process: the
  fallback path, and what ``solve()`` was before);
- driver: ``python fast-downward.py --alias lama-first`` as a process;
- ``POST /v1/solve``: the real service (``python -m app.cli serve``, SQLite) over loopback.

Tasks: blocksworld with 10 blocks (small; generated, fixed seed, against the LLM+P domain), the
LLM+P barman and storage p10 (medium), visitall on a 12x12 grid (large; generated). Also: the
The gap between ``POST /v1/solve`` and ``solve()`` is also given paired ("paired"): per round,
(the request's time - the planner time it reports) - (``solve()``'s time - its planner time),
median over rounds, so that the planner's own variance, larger than the gap, cancels. Also: the
first ``solve()`` of the process (the helper is started, the components run cold meanwhile),
throughput at concurrency = cores (floor and ``POST /v1/solve``, on the small task), and the idle
server's memory with its helper.

    python perf/warm_translator.py [--rounds 7] [--throughput-s 10] [--json]
"""

from __future__ import annotations

import argparse
import asyncio
import itertools
import json
import os
import queue
import random
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lean_http import Connection, TransportError  # noqa: E402
from load import Processes, domains_subset, start_service  # noqa: E402

from app.planning.downward import warm  # noqa: E402
from app.planning.downward.configs import get_config  # noqa: E402
from app.planning.downward.solve import Outcome, planner_paths, planner_version, solve  # noqa: E402

BENCH = ROOT.parent / "shared" / "bench"
CONFIG = "lama-first"
WAYS = ("floor", "solve", "solve_cold", "driver", "http")


def blocksworld_task(blocks: int, seed: int) -> str:
    """Random towers to random towers, in the LLM+P blocksworld's words."""
    rng = random.Random(seed)
    names = [f"b{i}" for i in range(1, blocks + 1)]

    def towers() -> list[list[str]]:
        order = names[:]
        rng.shuffle(order)
        stacks: list[list[str]] = []
        for name in order:
            if stacks and rng.random() < 0.6:
                rng.choice(stacks).append(name)
            else:
                stacks.append([name])
        return stacks

    init, goal = towers(), towers()
    facts = ["(arm-empty)"]
    for stack in init:
        facts.append(f"(on-table {stack[0]})")
        facts += [f"(on {top} {below})" for below, top in itertools.pairwise(stack)]
        facts.append(f"(clear {stack[-1]})")
    goals = [f"(on {top} {below})" for stack in goal
             for below, top in itertools.pairwise(stack)]
    return (f"(define (problem bw-{blocks}) (:domain blocksworld-4ops) (:objects {' '.join(names)})"
            f" (:init {' '.join(facts)}) (:goal (and {' '.join(goals)})))")


def visitall_task(side: int) -> str:
    """Visit every cell of a side x side grid, from a corner."""
    cells = [f"c{x}-{y}" for x in range(side) for y in range(side)]
    links = []
    for x in range(side):
        for y in range(side):
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                if 0 <= x + dx < side and 0 <= y + dy < side:
                    links.append(f"(connected c{x}-{y} c{x + dx}-{y + dy})")
    goal = " ".join(f"(visited {cell})" for cell in cells)
    return (f"(define (problem grid-{side}) (:domain grid-visit-all) (:objects {' '.join(cells)}"
            f" - place) (:init (at-robot c0-0) (visited c0-0) {' '.join(links)})"
            f" (:goal (and {goal})))")


def tasks() -> dict[str, tuple[str, str]]:
    llmp = BENCH / "llmp"
    return {
        "blocksworld-10 (small)": ((llmp / "blocksworld" / "domain.pddl").read_text(),
                                   blocksworld_task(10, seed=7)),
        "barman p10 (medium)": ((llmp / "barman" / "domain.pddl").read_text(),
                                (llmp / "barman" / "p10.pddl").read_text()),
        "storage p10 (medium)": ((llmp / "storage" / "domain.pddl").read_text(),
                                 (llmp / "storage" / "p10.pddl").read_text()),
        "visitall 12x12 (large)": ((BENCH / "visitall" / "domain.pddl").read_text(),
                                   visitall_task(12)),
    }


FLOOR_SCRIPT = """
import os, subprocess, sys, types
root, binary, search = sys.argv[1:4]
sys.path.insert(0, root)
import importlib.util
import fast_downward.translate.main, fast_downward.translate.options
spec = importlib.util.find_spec("fast_downward.translate.__main__")
code = spec.loader.get_code("fast_downward.translate.__main__")
import gc
gc.collect()
gc.freeze()  # as the warm helper does: the children's collections skip what was imported
print("ready", flush=True)
for line in sys.stdin:
    work = line.strip()
    pid = os.fork()
    if pid == 0:
        status = 1
        try:
            os.chdir(work)
            os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
            sys.argv = [spec.origin, "domain.pddl", "problem.pddl", "--sas-file", "output.sas"]
            exec(code, types.ModuleType("__main__").__dict__)
            status = 0
        except SystemExit as stop:
            status = stop.code if isinstance(stop.code, int) else 1
        finally:
            os._exit(status)
    ok = os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) == 0
    if ok:
        with open(os.path.join(work, "output.sas"), "rb") as sas:
            ok = subprocess.run([binary, "--search", search, "--internal-plan-file", "sas_plan"],
                                cwd=work, stdin=sas, stdout=subprocess.DEVNULL).returncode == 0
    print("ok" if ok else "failed", flush=True)
"""


class Floor:
    """A lean process that imported the translator once and, per task, runs it in a fork of
    itself, then the search binary: the least any way of running the two can cost."""

    def __init__(self) -> None:
        paths = planner_paths()
        self.process = subprocess.Popen(
            [paths.python, "-I", "-S", "-c", FLOOR_SCRIPT, str(paths.translator_root),
             str(paths.search_binary), get_config(CONFIG).search],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        assert self.process.stdin is not None and self.process.stdout is not None
        self.stdin, self.stdout = self.process.stdin, self.process.stdout
        if self.stdout.readline().strip() != "ready":
            raise RuntimeError("the floor process did not start")

    def run(self, domain: str, problem: str) -> int:
        """Return the plan's length."""
        with tempfile.TemporaryDirectory(prefix="duplex-floor-") as tmp:
            work = Path(tmp)
            (work / "domain.pddl").write_text(domain)
            (work / "problem.pddl").write_text(problem)
            self.stdin.write(f"{work}\n")
            self.stdin.flush()
            if self.stdout.readline().strip() != "ok":
                raise RuntimeError("floor: the planner failed")
            plan = (work / "sas_plan").read_text().splitlines()
            return sum(1 for line in plan if line.startswith("("))

    def close(self) -> None:
        self.stdin.close()
        self.process.wait()


class Floors:
    """Floor processes started up front, one per concurrent caller (each serves one task at a
    time)."""

    def __init__(self, count: int) -> None:
        self.all = [Floor() for _ in range(count)]
        self.free: queue.SimpleQueue[Floor] = queue.SimpleQueue()
        for floor in self.all:
            self.free.put(floor)

    def run(self, domain: str, problem: str) -> int:
        floor = self.free.get()
        try:
            return floor.run(domain, problem)
        finally:
            self.free.put(floor)

    def close(self) -> None:
        for floor in self.all:
            floor.close()


def run_driver(domain: str, problem: str) -> int:
    with tempfile.TemporaryDirectory(prefix="duplex-driver-") as tmp:
        work = Path(tmp)
        (work / "domain.pddl").write_text(domain)
        (work / "problem.pddl").write_text(problem)
        subprocess.run([sys.executable, str(planner_paths().driver_script), "--alias", CONFIG,
                        "domain.pddl", "problem.pddl"], cwd=work, stdout=subprocess.DEVNULL,
                       check=True)
        plan = (work / "sas_plan").read_text().splitlines()
        return sum(1 for line in plan if line.startswith("("))


class Solve:
    """``solve()`` as the service calls it; keeps the planner time of its last result."""

    def __init__(self) -> None:
        self.planner_s = 0.0

    def run(self, domain: str, problem: str) -> int:
        result = solve(domain, problem, config=CONFIG)
        if result.outcome is not Outcome.SOLVED:
            raise RuntimeError(f"solve(): {result.message}")
        self.planner_s = result.planner_time_s
        return len(result.plan)


def _set_warm(enabled: bool) -> None:
    # Not configure(): that would stop the helper, and its restart would disturb the timings.
    warm._translator().enabled = enabled


class Http:
    """``POST /v1/solve`` through the load test's lean client (``lean_http``: httpx's own time
    per request, 3 ms here, would count as the service's), one keep-alive connection per
    calling thread."""

    def __init__(self, url: str) -> None:
        address = urlsplit(url)
        self.host, self.port = address.hostname or "127.0.0.1", address.port or 80
        self.local = threading.local()
        self.planner_s = 0.0
        """The planner time the last answer reported (read between runs of one caller)."""

    def _connection(self) -> tuple[asyncio.AbstractEventLoop, Connection]:
        if not hasattr(self.local, "connection"):
            self.local.loop = asyncio.new_event_loop()
            self.local.connection = Connection(self.host, self.port)
        return self.local.loop, self.local.connection

    def run(self, domain: str, problem: str) -> int:
        loop, connection = self._connection()
        body = {"domain_pddl": domain, "problem_pddl": problem, "config": CONFIG, "time_limit": 60}
        try:
            response = loop.run_until_complete(connection.request("POST", "/v1/solve", json_body=body))
        except TransportError:
            # The server closed the kept-alive connection while it sat idle (between throughput
            # windows): the client has reconnected, and the request is safe to repeat.
            response = loop.run_until_complete(connection.request("POST", "/v1/solve", json_body=body))
        body = response.json()
        if response.status_code != 200 or body.get("status") != "solved":
            raise RuntimeError(f"POST /v1/solve: {response.status_code} {response.text[:300]}")
        self.planner_s = float(body["planner_time_s"])
        return len(body["plan"])


def timed(call: Callable[[str, str], int], domain: str, problem: str) -> tuple[float, int]:
    started = time.perf_counter()
    steps = call(domain, problem)
    return time.perf_counter() - started, steps


def throughput(ways: dict[str, Callable[[str, str], int]], domain: str, problem: str,
               workers: int, seconds: float, windows: int = 4) -> dict[str, float]:
    """Solves per second of each way with ``workers`` callers back to back, in ``windows``
    alternating windows of ``seconds / windows`` each (a shared machine's load drifts)."""
    counts = dict.fromkeys(ways, 0)
    spent = dict.fromkeys(ways, 0.0)
    with ThreadPoolExecutor(workers) as pool:
        for window in range(windows):
            for name in (list(ways) if window % 2 == 0 else list(ways)[::-1]):
                end = time.monotonic() + seconds / windows

                def loop(_: int, call: Callable[[str, str], int] = ways[name],
                         end: float = end) -> int:
                    done = 0
                    while time.monotonic() < end:
                        call(domain, problem)
                        done += 1
                    return done

                started = time.monotonic()
                counts[name] += sum(pool.map(loop, range(workers)))
                spent[name] += time.monotonic() - started
    return {name: counts[name] / spent[name] for name in ways}


def rss_kb(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def descendants(pid: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                parent = int((entry / "stat").read_text().rpartition(")")[2].split()[1])
            except OSError:
                continue
            children.setdefault(parent, []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[2])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--throughput-s", type=float, default=10.0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    work = tasks()
    cores = os.cpu_count() or 1
    floor = Floors(cores)
    report: dict[str, Any] = {"planner": planner_version(), "config": CONFIG, "cores": cores,
                              "rounds": args.rounds}
    small_domain, small_problem = work["blocksworld-10 (small)"]
    # The very first solve() of the process: it starts the helper and runs cold meanwhile.
    warm.configure(True)
    solver = Solve()
    first_s, _ = timed(solver.run, small_domain, small_problem)
    report["first_solve_ms"] = round(1000 * first_s, 1)
    if not warm.start(planner_paths()):
        raise RuntimeError("the warm translator did not start")
    procs = Processes()
    with tempfile.TemporaryDirectory(prefix="duplex-warm-bench-") as tmp_name:
        tmp = Path(tmp_name)
        env = {**os.environ, "DATABASE_URL": f"sqlite+aiosqlite:///{tmp / 'bench.db'}",
               "DUPLEX_RATE_LIMIT_PER_MINUTE": "100000000",
               "DUPLEX_DOMAINS_DIR": str(domains_subset(tmp, ["blocksworld"]))}
        for name in ("REDIS_URL", "DUPLEX_FAST_LLM_BASE_URL", "DUPLEX_SLOW_LLM_BASE_URL"):
            env.pop(name, None)
        try:
            url, server_pid = start_service(tmp, env, 0, procs)
            http = Http(url)
            http.run(small_domain, small_problem)  # its helper starts; wait until it serves
            time.sleep(1.0)
            ways: dict[str, Callable[[str, str], int]] = {
                "floor": floor.run, "solve": solver.run, "solve_cold": solver.run,
                "driver": run_driver, "http": http.run}
            times: dict[str, dict[str, list[float]]] = {t: {w: [] for w in WAYS} for t in work}
            steps: dict[str, set[int]] = {t: set() for t in work}
            # Per round, each way's time beyond the planner time it reported: their difference
            # is the service's cost over solve() with the planner's own variance cancelled.
            beyond: dict[str, dict[str, list[float]]] = {t: {"solve": [], "http": []} for t in work}
            reporters: dict[str, Solve | Http] = {"solve": solver, "http": http}
            for domain, problem in work.values():
                for way in WAYS:  # untimed: disk caches, the server's first parse
                    _set_warm(way != "solve_cold")
                    ways[way](domain, problem)
            for round_ in range(args.rounds):
                for index, (name, (domain, problem)) in enumerate(work.items()):
                    shift = (round_ + index) % len(WAYS)
                    for way in WAYS[shift:] + WAYS[:shift]:
                        _set_warm(way != "solve_cold")
                        elapsed, length = timed(ways[way], domain, problem)
                        times[name][way].append(elapsed)
                        steps[name].add(length)
                        if way in reporters:
                            beyond[name][way].append(elapsed - reporters[way].planner_s)
            _set_warm(True)
            rows = {}
            for name in work:
                med = {way: statistics.median(times[name][way]) * 1000 for way in WAYS}
                rows[name] = {
                    **{f"{way}_ms": round(value, 1) for way, value in med.items()},
                    "solve_over_floor": round(med["solve"] / med["floor"], 3),
                    "driver_over_solve": round(med["driver"] / med["solve"], 2),
                    "http_minus_solve_ms": round(med["http"] - med["solve"], 1),
                    "http_over_solve_paired_ms": round(1000 * statistics.median(
                        h - v for h, v in zip(beyond[name]["http"], beyond[name]["solve"],
                                              strict=True)), 1),
                    "cold_over_solve": round(med["solve_cold"] / med["solve"], 2),
                    "plan_lengths": sorted(steps[name]),
                }
            report["tasks"] = rows
            rates = throughput({"floor": floor.run, "http": http.run}, small_domain,
                               small_problem, cores, 2 * args.throughput_s)
            floor_tput, http_tput = rates["floor"], rates["http"]
            report["throughput"] = {"concurrency": cores, "floor_per_s": round(floor_tput, 2),
                                    "http_per_s": round(http_tput, 2),
                                    "http_over_floor": round(http_tput / floor_tput, 3)}
            time.sleep(3.0)  # idle
            helpers = descendants(server_pid)
            server_kb = rss_kb(server_pid)
            helper_kb = sum(rss_kb(pid) for pid in helpers)
            report["idle_rss_mb"] = {"server": round(server_kb / 1024, 1),
                                     "helpers": round(helper_kb / 1024, 1),
                                     "helper_count": len(helpers),
                                     "total": round((server_kb + helper_kb) / 1024, 1)}
        finally:
            procs.stop()
            floor.close()
    report["warm_stats"] = warm.stats().__dict__
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"{report['planner']}, {CONFIG}, {args.rounds} rounds interleaved, {cores} cores")
    print(f"first solve() of the process (helper starting, components cold): "
          f"{report['first_solve_ms']} ms")
    head = (f"{'task':<24} {'floor':>7} {'solve':>7} {'cold':>7} {'driver':>7} {'http':>7}"
            f" {'solve/floor':>11} {'driver/solve':>12} {'http-solve':>10} {'paired':>7}")
    print(head)
    for name, row in report["tasks"].items():
        print(f"{name:<24} {row['floor_ms']:>7} {row['solve_ms']:>7} {row['solve_cold_ms']:>7}"
              f" {row['driver_ms']:>7} {row['http_ms']:>7} {row['solve_over_floor']:>11}"
              f" {row['driver_over_solve']:>12} {row['http_minus_solve_ms']:>10}"
              f" {row['http_over_solve_paired_ms']:>7}")
    tput = report["throughput"]
    print(f"throughput at concurrency {cores} (small task): floor {tput['floor_per_s']}/s, "
          f"POST /v1/solve {tput['http_per_s']}/s ({tput['http_over_floor']:.0%} of the floor)")
    rss = report["idle_rss_mb"]
    print(f"idle server RSS: {rss['server']} MB + {rss['helper_count']} helper(s) "
          f"{rss['helpers']} MB = {rss['total']} MB")
    print(f"warm translator: {report['warm_stats']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
