"""No planner process and no planner work dir outlives the process that started it.

``solve`` runs Fast Downward's translator and search in their own sessions (so a timeout can kill
the whole group), forked by the warm translator's helper or started cold; a SIGKILL of the API or
of a worker must still take them down (helper included) at once, and the next start-up must
remove the work dirs the dead process left. Real ``duplex serve``, ``duplex
worker``, redis-server, Fast Downward and SIGKILL throughout; no LLM at all (the rule extractor).
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import json
import os
import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from conftest import BENCH, ROOT, start_server
from support.slow import (
    attempts,
    marked_processes,
    redis_url_for_tests,
    running_service,
    service_env,
    wait_final,
    wait_for,
)
from test_solve import GROUNDING_DOMAIN, GROUNDING_PROBLEM

from app.planning.downward.fork_server import CHILD_NAMES, HELPER_NAME
from app.planning.downward.process_guard import sweep_stale_work_dirs

WARM_HELPER = HELPER_NAME.decode()
WARM_TRANSLATOR = CHILD_NAMES["translate"].decode()

ORPHAN_GRACE_S = 3.0
"""How long after the SIGKILL no planner may be left."""
JOB_AFTER_RESTART_S = 120.0
"""Generous: the dead process's lease runs out, the sweeper re-enqueues, the redone replan
takes its 3 s of planning, on a shared test machine."""

# Blocks from one tower layout to another (each tower bottom first), planned with A* and LM-cut
# (see optimal_blocksworld): about a minute of search, far more than the 1 s fast budget the
# service gets here, so the job reaches the slow system's replan.
TWELVE_BLOCKS = ([["b2", "b8", "b11", "b1"], ["b7", "b12", "b5"], ["b6", "b3"], ["b9"],
                  ["b10", "b4"]],
                 [["b5"], ["b1", "b10"], ["b4"], ["b11", "b6", "b2"], ["b3"],
                  ["b7", "b8", "b12"], ["b9"]])

def blocks_task(towers: tuple[list[list[str]], list[list[str]]]) -> str:
    """A task in the words of the LLM+P blocksworld suite, from the towers before and after."""
    init, goal = towers
    lines = [f"You have {sum(map(len, init))} blocks."]
    lines += [f"{top} is on top of {below}." for tower in init
              for below, top in itertools.pairwise(tower)]
    lines += [f"{tower[0]} is on the table." for tower in init]
    lines += [f"{tower[-1]} is clear." for tower in init]
    lines += ["Your arm is empty.", "Your goal is to move the blocks."]
    lines += [f"{top} should be on top of {below}." for tower in goal
              for below, top in itertools.pairwise(tower)]
    return " ".join(lines)


def optimal_blocksworld(tmp: Path) -> Path:
    """A domains folder whose blocksworld plans with A* and LM-cut (the built-in one uses LAMA,
    which finds any blocksworld plan at once): the way to a long but finite search."""
    folder = tmp / "domains" / "blocksworld"
    if not folder.exists():
        folder.mkdir(parents=True)
        builtin = ROOT / "domains" / "blocksworld"
        (folder / "domain.pddl").symlink_to(builtin / "domain.pddl")
        spec = (builtin / "domain.yaml").read_text()
        assert "config: lama-first" in spec
        (folder / "domain.yaml").write_text(spec.replace("config: lama-first",
                                                         "config: seq-opt-lmcut"))
    return folder.parent


def planner_env(tmp: Path) -> dict[str, str]:
    """Settings that send the hard task to the slow system, whose replan then searches."""
    work_root = tmp / "tmp"
    work_root.mkdir(exist_ok=True)
    return {
        "TMPDIR": str(work_root),  # the planners' work dirs, apart from everyone else's
        "DUPLEX_DOMAINS_DIR": str(optimal_blocksworld(tmp)),
        "DUPLEX_CACHE_DIR": str(tmp / "cache"),
        "DUPLEX_FAST_PLANNER_TIME_LIMIT_S": "1",
        "DUPLEX_SLOW_PLANNER_TIME_LIMIT_S": "300",
        "DUPLEX_MAX_REQUEST_PLANNER_TIME_LIMIT_S": "120",
        "DUPLEX_PLANNER_MEMORY_LIMIT_MB": "512",
    }


def work_dirs(tmp: Path) -> list[str]:
    return sorted(entry.name for entry in (tmp / "tmp").iterdir()
                  if entry.name.startswith("duplex-fd-"))


def _cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _parent(pid: int) -> int:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return 0
    return int(stat.rpartition(")")[2].split()[1])


def _comm(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/comm").read_text().strip()
    except OSError:
        return ""


def _started_by(pid: int, parent: int | None) -> bool:
    """Whether ``parent`` started the planner ``pid``: cold, itself; warm, through its helper."""
    if parent is None:
        return True
    up = _parent(pid)
    return up == parent or (_comm(up) == WARM_HELPER and _parent(up) == parent)


def translators(mark: str, parent: int | None = None) -> list[int]:
    # A cold translator is an interpreter told to run the module; a warm one a child of the
    # helper (whose command line names the module too) that calls itself fd-translate.
    return [pid for pid in marked_processes(mark, helpers=True)
            if (_comm(pid) == WARM_TRANSLATOR
                or (b"fast_downward.translate" in _cmdline(pid) and _comm(pid) != WARM_HELPER
                    and b"fork_server.py" not in _cmdline(pid)))  # a helper still starting
            and _started_by(pid, parent)]


def searches(mark: str, parent: int | None = None) -> list[int]:
    found = []
    for pid in marked_processes(mark, helpers=True):
        with contextlib.suppress(OSError):
            if os.readlink(f"/proc/{pid}/exe").endswith("/downward") and _started_by(pid, parent):
                found.append(pid)
    return found


def _helper_of_a_live_service(pid: int) -> bool:
    """An idle warm helper still the child of the service that started it (which names itself
    in the helper's command line): a process that is alive, not an orphan."""
    words = _cmdline(pid).split(b"\0")
    return (_comm(pid) == WARM_HELPER and len(words) > 4 and words[4].isdigit()
            and _parent(pid) == int(words[4]))


def orphans(mark: str) -> list[int]:
    return [pid for pid in marked_processes(mark, helpers=True) if not _helper_of_a_live_service(pid)]


def assert_no_planner_left(mark: str) -> None:
    """Within ORPHAN_GRACE_S of the kill, no planner of this test is alive but the idle helpers
    of the processes not killed."""
    try:
        wait_for(lambda: not orphans(mark), ORPHAN_GRACE_S, "")
    except AssertionError:
        left = {pid: _cmdline(pid)[:120] for pid in orphans(mark)}
        raise AssertionError(f"planner processes outlived their parent: {left}") from None


def cpu_s(pid: int) -> float:
    """User and system CPU seconds of a process so far (0 once it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def written_bytes(pid: int) -> int:
    try:
        for line in Path(f"/proc/{pid}/io").read_text().splitlines():
            if line.startswith("wchar:"):
                return int(line.split()[1])
    except OSError:
        pass
    return -1


def wait_for_a_quiet_stretch(pid: int, after_cpu_s: float) -> None:
    """Return just after the search writes a line, once it has searched ``after_cpu_s``.

    A planner whose parent died is killed by its next write (SIGPIPE or EPIPE on the orphaned
    output pipe); what runs on is a planner between two writes. A* writes one line a layer of
    f values, each layer several times longer than all before it: just after a line that came
    this late, the search stays quiet for many seconds, on any machine.
    """
    written = written_bytes(pid)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        now = written_bytes(pid)
        if now < 0:
            raise AssertionError("the search ended before a quiet stretch")
        if now != written and cpu_s(pid) >= after_cpu_s:
            return
        written = now
        time.sleep(0.01)
    raise AssertionError("the search never reached a quiet stretch")


@pytest.fixture
def mark() -> Iterator[str]:
    value = f"orphans-{uuid.uuid4().hex[:8]}"
    yield value
    # Whatever the outcome, leave no runaway planner on a shared machine.
    for pid in marked_processes(value, helpers=True):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)




SOLVER = """
import asyncio, sys
from pathlib import Path
from app.planning.downward.solve import SolverLimits, solve
domain, problem = (Path(name).read_text() for name in sys.argv[1:3])
limits = SolverLimits(time_limit_s=120, memory_limit_mb=512)
asyncio.run(asyncio.to_thread(solve, domain, problem, limits=limits))  # as the service runs it
"""
"""A process that solves in a worker thread, as the API and the workers do."""


def start_solving(tmp: Path, mark: str, domain: str, problem: str) -> subprocess.Popen[bytes]:
    files = tmp / f"task-{uuid.uuid4().hex[:6]}"
    files.mkdir()
    (files / "domain.pddl").write_text(domain)
    (files / "problem.pddl").write_text(problem)
    (tmp / "tmp").mkdir(exist_ok=True)
    env = {**os.environ, "DUPLEX_TEST_MARK": mark, "TMPDIR": str(tmp / "tmp")}
    return subprocess.Popen([sys.executable, "-c", SOLVER, str(files / "domain.pddl"),
                             str(files / "problem.pddl")], cwd=ROOT, env=env)


def floortile_p10() -> tuple[str, str]:
    folder = BENCH / "llmp" / "floortile"
    if not folder.is_dir():
        pytest.skip("benchmark data not present")
    return (folder / "domain.pddl").read_text(), (folder / "p10.pddl").read_text()


@pytest.mark.parametrize("component", ["translator", "search"])
def test_a_killed_process_takes_its_planner_with_it(
    tmp_path: Path, mark: str, component: str,
) -> None:
    if component == "translator":
        domain, problem, running, quiet_after_s = (
            GROUNDING_DOMAIN, GROUNDING_PROBLEM, translators, 0.6)
    else:
        # LAMA's first plateau on floortile p10 comes within a second of search and lasts.
        domain, problem = floortile_p10()
        running, quiet_after_s = searches, 1.0
    solver = start_solving(tmp_path, mark, domain, problem)
    try:
        pid = wait_for(lambda: running(mark, solver.pid), 30, f"no {component} started")[0]
        wait_for(lambda: cpu_s(pid) >= quiet_after_s, 60, f"the {component} never got going")
        solver.kill()
        solver.wait()
        assert_no_planner_left(mark)
    finally:
        solver.kill()
        solver.wait()


def owned_dirs(root: Path, pid: int) -> list[str]:
    return sorted(entry.name for entry in root.iterdir()
                  if entry.name.startswith(f"duplex-fd-{pid}-"))


def test_the_sweep_removes_the_work_dirs_of_dead_processes_only(
    tmp_path: Path, mark: str,
) -> None:
    root = tmp_path / "tmp"
    dead = start_solving(tmp_path, mark, GROUNDING_DOMAIN, GROUNDING_PROBLEM)
    live = start_solving(tmp_path, mark, GROUNDING_DOMAIN, GROUNDING_PROBLEM)
    try:
        dead_dir, live_dir = (
            wait_for(functools.partial(owned_dirs, root, solver.pid), 30, "no work dir")[0]
            for solver in (dead, live))
        dead.kill()
        dead.wait()
        # A link named like a work dir: neither it nor what it leads to is touched.
        elsewhere = tmp_path / "elsewhere"
        elsewhere.mkdir()
        (elsewhere / "keep").write_text("not the planner's")
        (root / "duplex-fd-1-link").symlink_to(elsewhere, target_is_directory=True)
        # The unlocked kind an older version makes: it may be a live solve's.
        (root / "duplex-fd-k2v9x0qa").mkdir()

        assert sweep_stale_work_dirs(root) == [root / dead_dir]
        assert (root / live_dir / "problem.pddl").is_file()  # its solve goes on undisturbed
        assert (elsewhere / "keep").is_file() and (root / "duplex-fd-1-link").is_symlink()
        assert (root / "duplex-fd-k2v9x0qa").is_dir()

        live.kill()
        live.wait()
        assert sweep_stale_work_dirs(root) == [root / live_dir]
    finally:
        for solver in (dead, live):
            solver.kill()
            solver.wait()


def _post_in_background(url: str, path: str, body: dict[str, object]) -> subprocess.Popen[bytes]:
    # A request whose answer never comes (its server is killed): a process of its own, so the
    # test need not join a thread blocked on a dead socket.
    script = ("import contextlib, httpx, json, sys\n"
              "with contextlib.suppress(httpx.HTTPError):\n"
              "    httpx.post(sys.argv[1], json=json.loads(sys.argv[2]), timeout=120)\n")
    return subprocess.Popen([sys.executable, "-c", script, url + path, json.dumps(body)])


@pytest.mark.timeout(300)
def test_api_killed_mid_solve_leaves_no_planner_and_its_job_completes(
    tmp_path: Path, mark: str,
) -> None:
    # Embedded mode: the API runs the fast path and, in-process, the slow system.
    env = service_env(mark=mark, database_url=f"sqlite+aiosqlite:///{tmp_path / 'api.db'}",
                      redis_url=None, slow_url=None, fast_url=None, **planner_env(tmp_path))
    server = start_server(tmp_path, database_url=env["DATABASE_URL"], env=env)
    request: subprocess.Popen[bytes] | None = None
    try:
        with server.client() as client:
            response = client.post("/v1/plans", json={"domain": "blocksworld",
                                                      "task": blocks_task(TWELVE_BLOCKS)})
            assert response.status_code == 202, response.text
            job_id = response.json()["id"]
        # The fast path's planner is gone by the 202: this search is the slow system's replan.
        search = wait_for(lambda: searches(mark, server.process.pid), 30,
                          "the replan never searched")[0]
        wait_for_a_quiet_stretch(search, after_cpu_s=3.0)
        # Beside it, from POST /v1/solve, a translator that grounds for a long while.
        request = _post_in_background(server.url, "/v1/solve", {
            "domain_pddl": GROUNDING_DOMAIN, "problem_pddl": GROUNDING_PROBLEM,
            "time_limit": 100})
        translator = wait_for(lambda: translators(mark, server.process.pid), 30,
                              "the solve never translated")[0]
        wait_for(lambda: cpu_s(translator) >= 0.6, 60, "the translator never got going")
        left_behind = set(work_dirs(tmp_path))
        assert len(left_behind) == 2, left_behind

        server.process.kill()
        server.process.wait()
        assert_no_planner_left(mark)
    finally:
        server.stop()
        if request is not None:
            request.wait(timeout=30)

    # A budget that ends the redone replan soon.
    restarted = start_server(tmp_path, database_url=env["DATABASE_URL"],
                             env={**env, "DUPLEX_SLOW_PLANNER_TIME_LIMIT_S": "3"})
    try:
        # Its start-up swept the dead process's dirs (the redone replan may have made its own).
        assert not left_behind & set(work_dirs(tmp_path)), work_dirs(tmp_path)
        with restarted.client() as client:
            job = wait_final(client, job_id, seconds=JOB_AFTER_RESTART_S)
            history = attempts(client, job_id)
    finally:
        restarted.stop()
    assert_redone_once(job, history)
    assert not marked_processes(mark, helpers=True) and work_dirs(tmp_path) == []


def assert_redone_once(job: dict[str, Any], history: list[dict[str, Any]]) -> None:
    """The job the killed process worked was taken over and ended: its replan, redone once by
    the new process (the killed one stored nothing), ran out of the 3 s it was given."""
    assert job["status"] == "failed" and job["failure_reason"] == "planner_timeout", job
    assert [(a["kind"], a["failure_reason"]) for a in history] == [
        ("fast", "planner_timeout"), ("replan", "planner_timeout")], history


def _kill_the_worker_mid_replan(tmp: Path, mark: str,
                                redis_url: str) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    with (
        running_service(tmp, database="worker.db", mark=mark, redis_url=redis_url,
                        slow_url=None, fast_url=None, **planner_env(tmp)) as service,
        service.client() as client,
    ):
        response = client.post("/v1/plans", json={"domain": "blocksworld",
                                                  "task": blocks_task(TWELVE_BLOCKS)})
        assert response.status_code == 202, response.text
        job_id = response.json()["id"]
        worker = service.workers[0]
        search = wait_for(lambda: searches(mark, worker.process.pid), 30,
                          "the worker's replan never searched")[0]
        wait_for_a_quiet_stretch(search, after_cpu_s=3.0)
        left_behind = set(work_dirs(tmp))
        assert len(left_behind) == 1, left_behind

        worker.kill()
        assert_no_planner_left(mark)

        # Its start-up sweeps; it takes the job over once the dead worker's lease runs out, with
        # a budget that ends the redone replan soon.
        service.add_worker(DUPLEX_SLOW_PLANNER_TIME_LIMIT_S="3")
        wait_for(lambda: not left_behind & set(work_dirs(tmp)), 30,
                 f"the dead worker's work dir stays: {work_dirs(tmp)}")
        return wait_final(client, job_id, seconds=JOB_AFTER_RESTART_S), attempts(client, job_id)


@pytest.mark.timeout(300)
def test_worker_killed_mid_solve_leaves_no_planner_and_its_job_completes(
    tmp_path: Path, mark: str,
) -> None:
    for redis_url in redis_url_for_tests(tmp_path / "redis"):
        job, history = _kill_the_worker_mid_replan(tmp_path, mark, redis_url)
    assert_redone_once(job, history)
    assert not marked_processes(mark, helpers=True) and work_dirs(tmp_path) == []
