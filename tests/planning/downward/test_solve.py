"""The planner runner, against the real Fast Downward of the up-fast-downward wheel.

Every test that lets the planner run does so twice: through the warm translator (the default; the
test fails should a component fall back to a cold start) and cold. It records the processes
``solve`` starts and checks that none of their process groups survives, whatever the outcome.
"""

from __future__ import annotations

import fcntl
import importlib.util
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from support.slow import wait_for
from support.tasks import SWITCHES_DOMAIN, SWITCHES_PROBLEM, TOKENS_DOMAIN

from app.planning.downward import exitcodes, process, warm
from app.planning.downward.configs import UnknownPlannerConfigError
from app.planning.downward.process_guard import sweep_stale_work_dirs
from app.planning.downward.solve import (
    OUTPUT_TAIL_BYTES,
    Outcome,
    SolverLimits,
    available_configs,
    planner_paths,
    planner_version,
    solve,
    tail_text,
)
from app.planning.model.errors import PlannerUnavailableError, PlanningError
from app.planning.validate.validator import validate_texts

BENCH = Path(__file__).resolve().parents[4] / "shared" / "bench"
LLMP = BENCH / "llmp"
VISITALL = BENCH / "visitall"
needs_bench = pytest.mark.skipif(not BENCH.is_dir(), reason="benchmark data not present")

# ``lit`` is static (no action adds it), so a goal on a dark room can never hold.
LAMPS_DOMAIN = """
(define (domain lamps)
  (:requirements :strips :typing)
  (:types room)
  (:predicates (lit ?r - room) (visited ?r - room) (at ?r - room))
  (:action walk
    :parameters (?from ?to - room)
    :precondition (and (at ?from) (lit ?to))
    :effect (and (at ?to) (visited ?to) (not (at ?from)))))
"""
LAMPS_PROBLEM = """
(define (problem dark) (:domain lamps)
  (:objects hall cellar - room)
  (:init (at hall) (lit hall))
  (:goal (visited cellar)))
"""

# Flipping a switch reports ``done`` once some switch is on (a conditional effect): LM-cut and
# the landmark heuristics of seq-opt-bjolp refuse such tasks, lama-first plans them.


# Four free parameters over 40 objects: 2.5 million ground actions, a translator that grounds
# for many seconds, quietly, before it runs out of 512 MB.
GROUNDING_DOMAIN = """
(define (domain grounding)
  (:requirements :strips)
  (:predicates (item ?x) (linked ?a ?b ?c ?d))
  (:action link
    :parameters (?a ?b ?c ?d)
    :precondition (and (item ?a) (item ?b) (item ?c) (item ?d))
    :effect (linked ?a ?b ?c ?d)))
"""
GROUNDING_PROBLEM = (
    "(define (problem many) (:domain grounding) (:objects "
    + " ".join(f"o{i}" for i in range(40))
    + ") (:init " + " ".join(f"(item o{i})" for i in range(40))
    + ") (:goal (linked o0 o1 o2 o3)))"
)


def tokens_problem(tokens: int, slots: int) -> str:
    objects = " ".join(f"t{i}" for i in range(tokens)) + " - token "
    objects += " ".join(f"s{i}" for i in range(slots)) + " - slot"
    init = " ".join(f"(has t{i})" for i in range(tokens))
    init += " " + " ".join(f"(free s{i})" for i in range(slots))
    goal = " ".join(f"(filled s{i})" for i in range(slots))
    return (
        f"(define (problem use-{tokens}-{slots}) (:domain tokens) (:objects {objects}) "
        f"(:init {init}) (:goal (and {goal})))"
    )


def read(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def suite(name: str) -> Path:
    return VISITALL if name == "visitall" else LLMP / name


class Spawned:
    """The pids (each its own process group: ``solve`` starts every child in a new session)."""

    def __init__(self) -> None:
        self.pids: list[int] = []

    def survivors(self) -> list[str]:
        alive = []
        for pid in self.pids:
            try:
                os.killpg(pid, 0)
            except ProcessLookupError:
                pass
            else:
                alive.append(f"group {pid}")
            if Path(f"/proc/{pid}").exists():
                alive.append(f"process {pid} (not even reaped)")
        return alive


@pytest.fixture(scope="module", params=["warm", "cold"])
def planner_mode(request: pytest.FixtureRequest) -> Iterator[str]:
    """Components forked by the warm translator (one helper for all the module's warm tests:
    the tests run grouped by mode), or started cold."""
    wanted = request.param == "warm"
    warm.configure(wanted)
    if wanted:
        assert warm.start(planner_paths()), "the warm translator did not start"
    yield str(request.param)


@pytest.fixture
def no_fallback(planner_mode: str) -> Iterator[None]:
    before = warm.stats()
    yield
    if planner_mode == "warm":
        assert warm.stats().fallbacks == before.fallbacks, "a component ran cold"


@pytest.fixture
def own_helper() -> Iterator[None]:
    """For a test that starts helpers of its own: the module's mode is back afterwards."""
    enabled = warm.stats().enabled
    yield
    warm.configure(enabled)
    if enabled:
        assert warm.start(planner_paths())


@pytest.fixture
def spawned(monkeypatch: pytest.MonkeyPatch, no_fallback: None) -> Iterator[Spawned]:
    record = Spawned()

    class RecordingPopen(subprocess.Popen[bytes]):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            record.pids.append(self.pid)

    real_read_pid = warm._read_pid

    def recording_read_pid(conn: Any) -> int:
        pid = real_read_pid(conn)
        record.pids.append(pid)
        return pid

    monkeypatch.setattr(subprocess, "Popen", RecordingPopen)  # what a cold start uses
    monkeypatch.setattr(warm, "_read_pid", recording_read_pid)  # a child of the warm helper
    yield record
    assert not record.survivors()


def test_available_configs_name_at_least_the_documented_four() -> None:
    assert available_configs()[0] == "lama-first"
    assert {"lama-first", "seq-opt-lmcut", "seq-opt-bjolp", "lazy-greedy-ff"} <= set(
        available_configs()
    )


@needs_bench
@pytest.mark.parametrize(
    ("name", "problem"),
    [("blocksworld", "p02"), ("blocksworld", "p06"), ("grippers", "p03"), ("visitall", "p04")],
)
def test_solves_with_a_valid_unit_cost_plan(spawned: Spawned, name: str, problem: str) -> None:
    domain, task = read(suite(name) / "domain.pddl"), read(suite(name) / f"{problem}.pddl")
    result = solve(domain, task)
    assert result.outcome is Outcome.SOLVED, result.message
    assert result.plan and result.cost == len(result.plan)
    assert all(step == step.lower() and step.startswith("(") for step in result.plan)
    verdict = validate_texts(domain, task, list(result.plan))
    assert verdict.valid, verdict.reason
    assert result.config == "lama-first" and result.exit_code == 0
    assert f"{len(result.plan)} steps" in result.message
    assert math.isclose(
        result.planner_time_s, result.translate_time_s + result.search_time_s, abs_tol=1e-6
    )
    assert result.translate_time_s > 0 and 0 < result.search_time_s < 10
    assert "Solution found" in result.stdout and len(spawned.pids) == 2


@needs_bench
@pytest.mark.parametrize("config", ["seq-opt-lmcut", "seq-opt-bjolp", "lazy-greedy-ff"])
def test_every_config_solves_and_the_optimal_ones_are_no_longer(
    spawned: Spawned, config: str
) -> None:
    folder = LLMP / "blocksworld"
    domain, task = read(folder / "domain.pddl"), read(folder / "p04.pddl")
    first = solve(domain, task)
    other = solve(domain, task, config=config)
    assert other.outcome is Outcome.SOLVED and other.config == config, other.message
    assert validate_texts(domain, task, list(other.plan)).valid
    assert first.cost is not None and other.cost is not None
    if config.startswith("seq-opt"):
        assert other.cost <= first.cost


@needs_bench
def test_on_running_is_called_once_the_translator_runs_and_before_the_search(
    spawned: Spawned,
) -> None:
    # The API parses a request's PDDL only from then on: its own thread is idle by then.
    folder = LLMP / "blocksworld"
    started: list[list[int]] = []
    result = solve(read(folder / "domain.pddl"), read(folder / "p02.pddl"),
                   on_running=lambda: started.append(list(spawned.pids)))
    assert result.outcome is Outcome.SOLVED, result.message
    assert len(started) == 1 and len(started[0]) == 1  # the translator, not yet the search
    assert len(spawned.pids) == 2


def test_on_running_is_not_called_when_nothing_runs(spawned: Spawned) -> None:
    cancel = threading.Event()
    cancel.set()
    started: list[None] = []
    result = solve("(define (domain d))", "(define (problem p))", cancel=cancel,
                   on_running=lambda: started.append(None))
    assert result.outcome is Outcome.CANCELLED and not started and not spawned.pids


@needs_bench
def test_goal_that_already_holds_gives_the_empty_plan(spawned: Spawned) -> None:
    folder = LLMP / "blocksworld"
    result = solve(read(folder / "domain.pddl"), read(folder / "p01.pddl"))
    assert result.outcome is Outcome.SOLVED, result.message
    assert result.plan == () and result.cost == 0
    assert "already holds" in result.message


@pytest.mark.parametrize(
    ("domain", "problem"),
    [(TOKENS_DOMAIN, tokens_problem(3, 4)), (LAMPS_DOMAIN, LAMPS_PROBLEM)],
    ids=["relaxed-reachable", "static-goal"],
)
@pytest.mark.parametrize("config", ["lama-first", "seq-opt-lmcut"])
def test_unsolvable_is_reported_as_proven(
    spawned: Spawned, domain: str, problem: str, config: str
) -> None:
    result = solve(domain, problem, config=config)
    assert result.outcome is Outcome.UNSOLVABLE, result.message
    assert result.plan == () and result.cost is None
    assert result.exit_code == 11 and "proven unsolvable" in result.message


def test_the_same_domain_with_enough_tokens_solves(spawned: Spawned) -> None:
    # The unsolvable case above fails for its numbers, not for a broken domain text.
    result = solve(TOKENS_DOMAIN, tokens_problem(4, 4))
    assert result.outcome is Outcome.SOLVED and len(result.plan) == 4


@needs_bench
def test_timeout_kills_the_whole_group_on_time(spawned: Spawned) -> None:
    folder = LLMP / "floortile"  # its ground truths are hard for the planner itself
    started = time.monotonic()
    result = solve(
        read(folder / "domain.pddl"), read(folder / "p10.pddl"),
        limits=SolverLimits(time_limit_s=1.0),
    )
    elapsed = time.monotonic() - started
    assert result.outcome is Outcome.TIMEOUT, result.message
    assert result.exit_code is None and result.plan == ()
    assert 1.0 <= elapsed < 1.6  # the deadline counts from solve's start, not from a component's
    # The components' own walls leave out writing the task and the hop between them.
    assert elapsed - 0.05 <= result.planner_time_s <= elapsed
    assert "1 s time limit" in result.message
    assert len(spawned.pids) == 2  # the translator finished; the search was killed


@pytest.mark.parametrize(
    ("problem", "memory_mb", "exit_code", "component"),
    [
        # The interpreter cannot even start under 8 MB.
        (tokens_problem(2, 2), 8, 1, "translator"),
        # Python starts under 40 MB, and grounds this small task, but the search outgrows it.
        (tokens_problem(20, 21), 40, 22, "search"),
    ],
    ids=["translator", "search"],
)
def test_memout_is_reported_and_leaves_nothing(
    spawned: Spawned, problem: str, memory_mb: int, exit_code: int, component: str
) -> None:
    result = solve(
        TOKENS_DOMAIN, problem, limits=SolverLimits(time_limit_s=25, memory_limit_mb=memory_mb)
    )
    assert result.outcome is Outcome.MEMOUT, result.message
    assert result.exit_code == exit_code
    assert f"the {component}" in result.message and f"{memory_mb} MB" in result.message


@pytest.mark.parametrize(
    "stderr",
    [
        "Traceback (most recent call last):\nMemoryError\n",
        # How an interpreter dies when an mmap fails during its imports (seen on CI).
        "OSError: [Errno 12] Cannot allocate memory: '/usr/lib/python3.11/importlib'\n",
    ],
    ids=["MemoryError", "ENOMEM"],
)
def test_an_interpreter_that_cannot_start_under_the_limit_is_a_memout(stderr: str) -> None:
    run = process.Run(process.Stop.EXITED, 1, 0.05, "", stderr)
    verdict = exitcodes.translate_verdict(run, SolverLimits(memory_limit_mb=8))
    assert verdict is not None and verdict.outcome is Outcome.MEMOUT
    # Any other exit-1 failure of the translator stays an error.
    other = process.Run(process.Stop.EXITED, 1, 0.05, "", "OSError: [Errno 2] gone\n")
    verdict = exitcodes.translate_verdict(other, SolverLimits(memory_limit_mb=8))
    assert verdict is not None and verdict.outcome is Outcome.ERROR


def _search_pid(spawned: Spawned, timeout_s: float) -> int:
    # The second child is the search; wait until its launcher has exec'd the binary.
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if len(spawned.pids) == 2:
            pid = spawned.pids[1]
            try:
                if os.readlink(f"/proc/{pid}/exe").endswith("/downward"):
                    return pid
            except OSError:
                pass
        time.sleep(0.005)
    raise AssertionError("the search never started")


def _limit(pid: int, name: str) -> str:
    for line in Path(f"/proc/{pid}/limits").read_text().splitlines():
        if line.startswith(name):
            return line.split()[len(name.split())]
    raise AssertionError(f"no {name} in /proc/{pid}/limits")


def _hard_limit(pid: int, name: str) -> str:
    for line in Path(f"/proc/{pid}/limits").read_text().splitlines():
        if line.startswith(name):
            return line.split()[len(name.split()) + 1]
    raise AssertionError(f"no {name} in /proc/{pid}/limits")


@needs_bench
def test_cancel_kills_a_running_search_promptly(spawned: Spawned) -> None:
    folder = LLMP / "floortile"
    cancel = threading.Event()
    results = []
    limits = SolverLimits(time_limit_s=20, memory_limit_mb=1000)
    worker = threading.Thread(target=lambda: results.append(solve(
        read(folder / "domain.pddl"), read(folder / "p10.pddl"), limits=limits, cancel=cancel,
    )))
    worker.start()
    pid = _search_pid(spawned, timeout_s=10)
    # The limits are in force in the search itself, not just in our bookkeeping.
    assert _limit(pid, "Max address space") == str(1000 * 1024 * 1024)
    assert 1 <= int(_limit(pid, "Max cpu time")) <= 20
    assert os.getpgid(pid) == pid and os.getsid(pid) == pid
    time.sleep(0.2)
    cancelled_at = time.monotonic()
    cancel.set()
    worker.join(timeout=5)
    latency = time.monotonic() - cancelled_at
    assert results and results[0].outcome is Outcome.CANCELLED
    assert results[0].exit_code is None and "searching" in results[0].message
    assert latency < 0.2, f"took {latency:.3f} s to stop"


def test_the_translator_runs_under_a_cpu_limit_too(spawned: Spawned) -> None:
    # The backstop should this process die and the parent-death signal not come (not Linux).
    cancel = threading.Event()
    limits = SolverLimits(time_limit_s=7.5, memory_limit_mb=512)
    worker = threading.Thread(target=solve, args=(GROUNDING_DOMAIN, GROUNDING_PROBLEM),
                              kwargs={"limits": limits, "cancel": cancel})
    worker.start()
    try:
        pid = wait_for(lambda: spawned.pids, 10, "the translator never started")[0]
        # Its boot sets the limits first thing; then it grounds for many seconds.
        wait_for(lambda: _limit(pid, "Max cpu time") != "unlimited", 10,
                 "the translator has no CPU limit")
        assert (_limit(pid, "Max cpu time"), _hard_limit(pid, "Max cpu time")) == ("8", "9")
        assert _limit(pid, "Max address space") == str(512 * 1024 * 1024)
    finally:
        cancel.set()
        worker.join(timeout=10)


def test_a_translator_stopped_by_its_cpu_limit_is_a_timeout(
    spawned: Spawned, tmp_path: Path
) -> None:
    (tmp_path / "domain.pddl").write_text(GROUNDING_DOMAIN)
    (tmp_path / "problem.pddl").write_text(GROUNDING_PROBLEM)
    run = warm.run_planner_component(
        "translate", ("domain.pddl", "problem.pddl", "--sas-file", "output.sas"),
        paths=planner_paths(), work=tmp_path, stdin_name=None, memory=512 * 1024 * 1024,
        cpu_s=1, deadline=time.monotonic() + 60, cancel=None)
    # SIGXCPU, which Fast Downward's translator turns into its "out of time" exit code.
    assert run.stop is process.Stop.EXITED and run.exit_code == 21, run.stderr
    assert run.wall_s < 30
    verdict = exitcodes.translate_verdict(run, SolverLimits(time_limit_s=1))
    assert verdict is not None and verdict.outcome is Outcome.TIMEOUT


@needs_bench
def test_a_solves_work_dir_is_named_for_its_process_and_held_until_it_ends(
    spawned: Spawned, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    folder = LLMP / "floortile"
    cancel = threading.Event()
    worker = threading.Thread(
        target=solve, args=(read(folder / "domain.pddl"), read(folder / "p10.pddl")),
        kwargs={"limits": SolverLimits(time_limit_s=20), "cancel": cancel})
    worker.start()
    try:
        _search_pid(spawned, timeout_s=10)
        (work,) = tmp_path.iterdir()
        assert work.name.startswith(f"duplex-fd-{os.getpid()}-"), work.name
        assert (work / "output.sas").is_file()
        held = os.open(work, os.O_RDONLY | os.O_DIRECTORY)
        try:
            with pytest.raises(BlockingIOError):
                fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        finally:
            os.close(held)
        assert sweep_stale_work_dirs(tmp_path) == [] and work.is_dir()
    finally:
        cancel.set()
        worker.join(timeout=10)
    assert list(tmp_path.iterdir()) == []


@needs_bench
def test_cancel_set_before_the_call_starts_nothing(spawned: Spawned) -> None:
    cancel = threading.Event()
    cancel.set()
    folder = LLMP / "blocksworld"
    result = solve(read(folder / "domain.pddl"), read(folder / "p02.pddl"), cancel=cancel)
    assert result.outcome is Outcome.CANCELLED and spawned.pids == []


@needs_bench
def test_broken_pddl_is_invalid_input_with_the_translators_reason(spawned: Spawned) -> None:
    folder = LLMP / "blocksworld"
    broken = read(folder / "domain.pddl").rstrip().removesuffix(")")
    result = solve(broken, read(folder / "p02.pddl"))
    assert result.outcome is Outcome.INVALID_INPUT
    assert result.exit_code == 31 and "\n" not in result.message
    assert "Missing ')'" in result.message and "domain" in result.message
    assert len(spawned.pids) == 1  # the search never ran


@needs_bench
def test_domain_name_mismatch_is_invalid_input_naming_both(spawned: Spawned) -> None:
    folder = LLMP / "blocksworld"
    problem = read(folder / "p02.pddl").replace("(:domain blocksworld-4ops)", "(:domain bw)")
    result = solve(read(folder / "domain.pddl"), problem)
    assert result.outcome is Outcome.INVALID_INPUT, result.message
    assert "(bw)" in result.message and "(blocksworld-4ops)" in result.message


@needs_bench
def test_undeclared_constant_is_invalid_input_naming_it(spawned: Spawned) -> None:
    folder = LLMP / "tyreworld"  # its domain.pddl uses constants it never declares
    result = solve(read(folder / "domain.pddl"), read(folder / "p01.pddl"))
    assert result.outcome is Outcome.INVALID_INPUT
    assert "Undefined object" in result.message and "wrench" in result.message


@pytest.mark.parametrize("config", ["seq-opt-lmcut", "seq-opt-bjolp"])
def test_config_without_conditional_effects_is_invalid_input_naming_it(
    spawned: Spawned, config: str
) -> None:
    result = solve(SWITCHES_DOMAIN, SWITCHES_PROBLEM, config=config)
    assert result.outcome is Outcome.INVALID_INPUT
    assert result.exit_code == 34
    assert f"'{config}'" in result.message and "onditional effects" in result.message


def test_lama_first_plans_the_conditional_effect_domain(spawned: Spawned) -> None:
    result = solve(SWITCHES_DOMAIN, SWITCHES_PROBLEM)
    assert result.outcome is Outcome.SOLVED
    assert validate_texts(SWITCHES_DOMAIN, SWITCHES_PROBLEM, list(result.plan)).valid


@needs_bench
def test_unknown_config_raises_before_anything_runs(spawned: Spawned) -> None:
    folder = LLMP / "blocksworld"
    with pytest.raises(UnknownPlannerConfigError, match="lama-first") as caught:
        solve(read(folder / "domain.pddl"), read(folder / "p02.pddl"), config="lama-last")
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, PlanningError)
    assert "lama-last" in str(caught.value) and spawned.pids == []


@pytest.mark.parametrize("limits", [{"time_limit_s": 0}, {"memory_limit_mb": -1}])
def test_limits_refuse_nonsense(limits: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        SolverLimits(**limits)  # type: ignore[arg-type]


def test_output_is_bounded_and_keeps_the_tail() -> None:
    long = "x" * OUTPUT_TAIL_BYTES + "the end\n"
    kept = tail_text(long, "")
    assert len(kept.encode()) == OUTPUT_TAIL_BYTES and kept.endswith("the end\n")


CHATTY = (
    "import sys\n"
    "for n in range(30000):\n"
    "    print(f'line {n} ' + 'x' * 90, flush=n % 100 == 0)\n"
    "print('the end')\n"
    "sys.stderr.write('e' * 200_000 + 'last error')\n"
)
"""About 3 MB on stdout and 200 KB on stderr: far more than a pipe holds."""


@pytest.mark.parametrize("pidfd", [True, False], ids=["pidfd", "polling"])
def test_a_component_that_writes_a_lot_neither_blocks_nor_keeps_it_all(
    pidfd: bool, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    if not pidfd:
        def no_pidfd(pid: int) -> int:
            raise OSError("pidfd_open is not allowed here")

        monkeypatch.setattr(process.os, "pidfd_open", no_pidfd)
    started = time.monotonic()
    run = process.run_component(
        "chatty", (sys.executable, "-c", CHATTY), work=tmp_path,
        stdin_name=None, deadline=time.monotonic() + 30, cancel=None,
    )
    assert run.stop is process.Stop.EXITED and run.exit_code == 0
    assert time.monotonic() - started < 10  # nowhere near the deadline: it never stalled
    assert run.stdout.endswith("the end\n") and run.stderr.endswith("last error")
    assert len(run.stdout.encode()) == OUTPUT_TAIL_BYTES
    assert len(run.stderr.encode()) == OUTPUT_TAIL_BYTES
    assert list(tmp_path.iterdir()) == []  # the output went through pipes, not files


def test_planner_paths_and_version() -> None:
    paths = planner_paths()
    assert os.access(paths.search_binary, os.X_OK) and paths.driver_script.is_file()
    assert (paths.translator_root / "fast_downward" / "translate").is_dir()
    assert planner_version().startswith("Fast Downward 26.")


def test_missing_wheel_raises_planner_unavailable(monkeypatch: pytest.MonkeyPatch) -> None:
    real_find_spec = importlib.util.find_spec

    def find_spec(name: str, package: str | None = None) -> Any:
        return None if name == "up_fast_downward" else real_find_spec(name, package)

    planner_paths.cache_clear()
    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    try:
        with pytest.raises(PlannerUnavailableError, match="up-fast-downward"):
            planner_paths()
    finally:
        monkeypatch.undo()
        planner_paths.cache_clear()
    assert planner_paths().search_binary.is_file()


@pytest.mark.parametrize("component", ["translate", "search"])
def test_a_helper_killed_mid_solve_costs_a_cold_start_not_the_answer(
    own_helper: None, monkeypatch: pytest.MonkeyPatch, component: str
) -> None:
    warm.configure(True)
    assert warm.start(planner_paths())
    before = warm.stats()
    assert before.running and before.starts == 1
    started: list[int] = []
    real_read_pid = warm._read_pid

    def kill_the_helper_once_the_component_runs(conn: Any) -> int:
        pid = real_read_pid(conn)
        started.append(pid)
        if len(started) == (1 if component == "translate" else 2):
            helper = warm.stats().helper_pid
            assert helper is not None
            os.kill(helper, signal.SIGKILL)
        return pid

    monkeypatch.setattr(warm, "_read_pid", kill_the_helper_once_the_component_runs)
    result = solve(TOKENS_DOMAIN, tokens_problem(4, 4))
    assert result.outcome is Outcome.SOLVED and len(result.plan) == 4, result.message
    after = warm.stats()
    # The component ran again cold; after a translate, the search too unless the new helper
    # was up by then.
    assert after.fallbacks - before.fallbacks in ({1, 2} if component == "translate" else {1})
    # Forked children die with the helper (their parent-death signal); a new helper comes up.
    wait_for(lambda: not any(Path(f"/proc/{pid}").exists() for pid in started), 5,
             "a child of the killed helper lives on")
    wait_for(lambda: warm.stats().running and warm.stats().starts == before.starts + 1, 30,
             "no new helper started")
    assert solve(TOKENS_DOMAIN, tokens_problem(4, 4)).outcome is Outcome.SOLVED
    assert warm.stats().fallbacks == after.fallbacks  # the new helper serves


def test_a_helper_that_cannot_start_leaves_every_solve_cold_but_answered(
    own_helper: None, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(warm, "_SERVER_SCRIPT", tmp_path / "missing.py")
    warm.configure(True)
    assert not warm.start(planner_paths())
    first = solve(TOKENS_DOMAIN, tokens_problem(4, 4))
    second = solve(TOKENS_DOMAIN, tokens_problem(4, 4))
    assert first.outcome is second.outcome is Outcome.SOLVED
    stats = warm.stats()
    assert stats.fallbacks == 4 and stats.starts == 0 and not stats.running


def test_a_forked_child_of_the_service_does_not_share_its_helper(own_helper: None) -> None:
    warm.configure(True)
    assert warm.start(planner_paths())
    parent_helper = warm.stats().helper_pid
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: report its own helper and leave at once
        try:
            ok = warm.start(planner_paths()) and (
                solve(TOKENS_DOMAIN, tokens_problem(4, 4)).outcome is Outcome.SOLVED)
            os.write(write_end, f"{int(ok)} {warm.stats().helper_pid}".encode())
        finally:
            os._exit(0)
    os.close(write_end)
    answer = os.read(read_end, 100).decode().split()
    os.close(read_end)
    os.waitpid(pid, 0)
    assert answer[0] == "1" and answer[1] not in {"None", str(parent_helper)}
    assert warm.stats().helper_pid == parent_helper
