"""Run Fast Downward on a domain and a problem text and say what came of it.

We run the two components ourselves instead of the ``fast-downward.py`` driver: the translator
(``python -m fast_downward.translate``) writes ``output.sas``, the search binary reads it and
writes ``sas_plan``. That saves the driver's own interpreter start and imports on every call.
Each component runs in a fresh temporary directory, in its own session (so its own process
group: on timeout or cancel we kill the whole group, never just the leader), under an address
space limit, a CPU-time limit and our wall-clock deadline. For the search the CPU limit is the
planner's own graceful time limit; for both it is a backstop. Should this process die, a
parent-death signal kills both at once and the next start-up removes the work dir (see
``process_guard``). Exit codes follow Fast Downward's ``driver/returncodes.py``.

``solve`` blocks; the service calls it in a worker thread and sets ``cancel`` to stop it.
"""

from __future__ import annotations

import contextlib
import enum
import fcntl
import functools
import importlib.util
import math
import os
import re
import select
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from app.planning.downward.configs import CONFIGS, DEFAULT_CONFIG, PlannerConfig, get_config
from app.planning.downward.process_guard import PARENT_DEATH_BOOT, parent_argument, work_dir
from app.planning.model.errors import PlannerUnavailableError

# Raw planner output kept in a result, per stream; the tail is kept because that is where the
# outcome and the error are printed.
OUTPUT_TAIL_BYTES = 64 * 1024
_READ_BYTES = 64 * 1024
# How often a waiting solve looks at ``cancel`` and reads the planner's output: the service
# expects a cancelled solve to be gone within about 0.2 s. A process exit wakes the wait at
# once (pidfd), not on this tick.
POLL_S = 0.02
# Kernel buffer asked for each output pipe (Linux caps it at fs.pipe-max-size, 1 MiB by
# default): output between two ticks waits there.
_PIPE_BYTES = 1 << 20
# Quoted planner reasons are cut to this so a message stays one readable line.
REASON_CHARS = 300

# Fast Downward's exit codes (driver/returncodes.py of the wheel).
_SUCCESS = 0
_PLAN_FOUND_CODES = frozenset({0, 1, 2, 3})  # 1-3: plan found, then out of memory/time
_TRANSLATE_UNSOLVABLE = 10
_SEARCH_UNSOLVABLE = 11
_SEARCH_UNSOLVED_INCOMPLETE = 12
_SEARCH_UNSOLVABLE_WITHIN_BOUND = 13
_TRANSLATE_OUT_OF_MEMORY = 20
_TRANSLATE_OUT_OF_TIME = 21
_SEARCH_OUT_OF_MEMORY = 22
_SEARCH_OUT_OF_TIME = 23
_SEARCH_OUT_OF_MEMORY_AND_TIME = 24
_TRANSLATE_INPUT_ERROR = 31
_SEARCH_INPUT_ERROR = 33
_SEARCH_UNSUPPORTED = 34
_DRIVER_CRITICAL_ERROR = 35

# Planner processes yield the CPU to the service's own threads: on a machine whose cores the
# planners fill, a request's database and HTTP work would otherwise wait behind the searches.
PLANNER_NICENESS = 5

# The limits and the parent-death signal are set in the child itself, not in a ``preexec_fn``:
# the service calls ``solve`` from worker threads, and CPython documents ``preexec_fn`` as unsafe
# (the forked child can deadlock) in a process with threads. ``-I -S`` keeps these interpreters'
# start-up short and independent of the caller's environment. Both boots take the parent's pid,
# the memory and the CPU limit first.
_BOOT = f"""\
import os, resource, sys
{PARENT_DEATH_BOOT}
os.nice({PLANNER_NICENESS})
def cap(kind, soft, hard):
    ceiling = resource.getrlimit(kind)[1]
    if ceiling != resource.RLIM_INFINITY:
        soft, hard = min(soft, ceiling), min(hard, ceiling)
    resource.setrlimit(kind, (soft, hard))
memory, cpu = int(sys.argv.pop(1)), int(sys.argv.pop(1))
cap(resource.RLIMIT_AS, memory, memory)
# Soft limit: SIGXCPU, which the translator turns into exit code 21 and the search into 23; the
# hard one kills a second later should that not happen.
cap(resource.RLIMIT_CPU, cpu, cpu + 1)
"""
# The translator's root is put on ``sys.path`` by hand.
_TRANSLATE_BOOT = _BOOT + """\
sys.path.insert(0, sys.argv.pop(1))
import runpy
runpy.run_module("fast_downward.translate", run_name="__main__", alter_sys=True)
"""
_SEARCH_BOOT = _BOOT + f"""\
try:
    os.execv(sys.argv[1], sys.argv[1:])
except (OSError, MemoryError) as err:
    sys.stderr.write(f"cannot start the search binary: {{err!r}}\\n")
    out_of_memory = isinstance(err, MemoryError) or getattr(err, "errno", None) == 12
    os._exit({_SEARCH_OUT_OF_MEMORY} if out_of_memory else {_DRIVER_CRITICAL_ERROR})
"""

_PYTHON_OUT_OF_MEMORY = ("MemoryError", "[Errno 12] Cannot allocate memory")
_COST_LINE = re.compile(r"^;\s*cost\s*=\s*(\d+)", re.MULTILINE)
_VERSION_LINE = re.compile(r"""__version__\s*=\s*["']([^"']+)["']""")


class Outcome(enum.StrEnum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    MEMOUT = "memout"
    INVALID_INPUT = "invalid_input"
    ERROR = "error"
    CANCELLED = "cancelled"


@dataclass(frozen=True)
class SolverLimits:
    time_limit_s: float = 10.0
    """Wall-clock budget of translate and search together."""
    memory_limit_mb: int = 2048
    """Address-space limit of each component."""

    def __post_init__(self) -> None:
        if not self.time_limit_s > 0 or math.isinf(self.time_limit_s):
            raise ValueError(f"time_limit_s must be a positive number, got {self.time_limit_s}")
        if self.memory_limit_mb <= 0:
            raise ValueError(f"memory_limit_mb must be positive, got {self.memory_limit_mb}")


@dataclass(frozen=True)
class SolveResult:
    outcome: Outcome
    plan: tuple[str, ...]
    """Steps like ``(pick-up b1)``, lower case, in order; empty unless solved."""
    cost: int | None
    config: str
    planner_time_s: float
    """Wall time of translate and search."""
    translate_time_s: float
    search_time_s: float
    exit_code: int | None
    """Of the last component that ran; None when it was killed or never started."""
    message: str
    """One line a person can act on."""
    stdout: str
    stderr: str


@dataclass(frozen=True)
class PlannerPaths:
    python: str
    """The interpreter that runs the translator."""
    translator_root: Path
    """The ``sys.path`` entry that holds the ``fast_downward.translate`` package."""
    search_binary: Path
    driver_script: Path
    """``fast-downward.py``; we do not use it, the overhead benchmark does."""

    def translator_argv(self, memory_bytes: int, cpu_s: int, *args: str) -> tuple[str, ...]:
        """Return the command that runs the translator on ``args`` under the limits, as a
        child of this process (it dies with it)."""
        boot = (self.python, "-I", "-S", "-c", _TRANSLATE_BOOT, parent_argument())
        return (*boot, str(memory_bytes), str(cpu_s), str(self.translator_root), *args)

    def search_argv(self, memory_bytes: int, cpu_s: int, *args: str) -> tuple[str, ...]:
        """Return the command that runs the search binary on ``args`` under the limits, as a
        child of this process (it dies with it)."""
        boot = (self.python, "-I", "-S", "-c", _SEARCH_BOOT, parent_argument())
        return (*boot, str(memory_bytes), str(cpu_s), str(self.search_binary), *args)


def available_configs() -> tuple[str, ...]:
    """Return the names ``solve`` accepts as ``config``."""
    return tuple(CONFIGS)


@functools.cache
def planner_paths() -> PlannerPaths:
    """Locate the wheel's search binary and translator; raise PlannerUnavailableError if absent."""
    # find_spec on a top-level name does not import it (its __init__ needs unified_planning).
    spec = importlib.util.find_spec("up_fast_downward")
    locations = list(spec.submodule_search_locations or []) if spec is not None else []
    if not locations:
        raise PlannerUnavailableError(
            "Fast Downward is not installed: the 'up-fast-downward' package is missing"
        )
    root = Path(locations[0]) / "downward"
    binary = root / "builds" / "release" / "bin" / "downward"
    if not (binary.is_file() and os.access(binary, os.X_OK)):
        raise PlannerUnavailableError(f"Fast Downward search binary missing: {binary}")
    return PlannerPaths(
        python=sys.executable,
        translator_root=_translator_root(binary.parent),
        search_binary=binary,
        driver_script=root / "fast-downward.py",
    )


def _translator_root(bin_dir: Path) -> Path:
    # Prefer the translator built with the binary (the one the driver runs): its output format
    # is the one the binary reads. The separate PyPI package is the fallback.
    if (bin_dir / "fast_downward" / "translate" / "__main__.py").is_file():
        return bin_dir
    spec = importlib.util.find_spec("fast_downward.translate")
    if spec is None or spec.origin is None:
        raise PlannerUnavailableError("the Fast Downward translator cannot be found")
    return Path(spec.origin).parents[2]


@functools.cache
def planner_version() -> str:
    """Return e.g. ``Fast Downward 26.6 (7ea275526)``; raise PlannerUnavailableError if absent."""
    paths = planner_paths()
    version_file = paths.driver_script.parent / "driver" / "version.py"
    found = _VERSION_LINE.search(version_file.read_text()) if version_file.is_file() else None
    version = f"Fast Downward {found.group(1) if found else 'unknown version'}"
    try:
        revision = subprocess.run(
            [str(paths.search_binary), "--internal-git-revision"],
            capture_output=True, text=True, timeout=10, check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return version
    return f"{version} ({revision})" if revision else version


class _Stop(enum.Enum):
    EXITED = "exited"
    TIMED_OUT = "timed_out"
    CANCELLED = "cancelled"


@dataclass(frozen=True)
class _Run:
    """One component's run: how it ended, its exit code (None if we killed it), its output."""

    stop: _Stop
    exit_code: int | None
    wall_s: float
    stdout: str
    stderr: str


def _kill_group(pgid: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(pgid, signal.SIGKILL)


class _PipeTail:
    """The read end of a child's stdout or stderr, keeping only the last OUTPUT_TAIL_BYTES.

    A pipe instead of a file: no file to create, read back and delete per stream (about 0.3 ms
    a solve), and no disk filled by a chatty search. It is read on the waiting loop's tick, not
    on every write (the search flushes each line): a large pipe buffer holds what comes in
    between, and a child that fills it only waits for the next tick.
    """

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.open = True
        self._data = bytearray()
        os.set_blocking(fd, False)
        with contextlib.suppress(AttributeError, OSError):  # Linux only; capped by the system
            fcntl.fcntl(fd, fcntl.F_SETPIPE_SZ, _PIPE_BYTES)

    @classmethod
    def open_pipe(cls, opened: contextlib.ExitStack, write_ends: list[int]) -> _PipeTail:
        """A new pipe: its read end closed with ``opened``, its write end added to
        ``write_ends`` (for the child; the caller closes it)."""
        read_end, write_end = os.pipe()
        opened.callback(os.close, read_end)
        write_ends.append(write_end)
        return cls(read_end)

    def drain(self) -> None:
        """Read what is there without waiting (a process that outlived the group's kill for a
        moment must not hold us up)."""
        while self.open:
            try:
                chunk = os.read(self.fd, _READ_BYTES)
            except BlockingIOError:
                return
            if not chunk:
                self.open = False
                return
            self._data += chunk
            if len(self._data) > 2 * OUTPUT_TAIL_BYTES:
                del self._data[:-OUTPUT_TAIL_BYTES]

    def text(self) -> str:
        return bytes(self._data[-OUTPUT_TAIL_BYTES:]).decode("utf-8", errors="replace")


def _await_exit(
    pid: int, deadline: float, cancel: threading.Event | None, tails: tuple[_PipeTail, ...]
) -> _Stop:
    # Waits without reaping, so the group id stays taken (by the zombie leader) until we have
    # killed the group: it can never name another process's group.
    try:
        pidfd: int | None = os.pidfd_open(pid)
    except (AttributeError, OSError):  # not Linux >= 5.3, or a sandbox forbids it
        pidfd = None
    poller = select.poll()
    if pidfd is not None:
        poller.register(pidfd, select.POLLIN)
    backoff = 0.001
    try:
        while True:
            for tail in tails:
                tail.drain()
            if cancel is not None and cancel.is_set():
                return _Stop.CANCELLED
            left = deadline - time.monotonic()
            if left <= 0:
                return _Stop.TIMED_OUT
            step = min(left, POLL_S)
            if pidfd is not None:
                if poller.poll(math.ceil(step * 1000)):
                    return _Stop.EXITED
                continue
            if os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None:
                return _Stop.EXITED
            # No exit event to wake us: look again on a growing interval.
            backoff = min(backoff * 2, step)
            time.sleep(backoff)
    finally:
        if pidfd is not None:
            os.close(pidfd)


def _run_component(
    name: str,
    argv: tuple[str, ...],
    *,
    work: Path,
    stdin_name: str | None,
    deadline: float,
    cancel: threading.Event | None,
) -> _Run:
    started = time.monotonic()
    stdin_path = work / stdin_name if stdin_name is not None else os.devnull
    with contextlib.ExitStack() as opened:
        stdin = opened.enter_context(open(stdin_path, "rb"))
        write_ends: list[int] = []
        opened.callback(_close_all, write_ends)
        tails = (_PipeTail.open_pipe(opened, write_ends), _PipeTail.open_pipe(opened, write_ends))
        try:
            proc = subprocess.Popen(
                argv, cwd=work, stdin=stdin, stdout=write_ends[0], stderr=write_ends[1],
                start_new_session=True,
            )
        except OSError as err:  # no interpreter, no fork (process or memory limits)
            raise PlannerUnavailableError(f"cannot start the {name}: {err}") from err
        finally:
            # Only the child writes: its exit is then the pipes' end of file.
            _close_all(write_ends)
        stop = _Stop.TIMED_OUT
        try:
            stop = _await_exit(proc.pid, deadline, cancel, tails)
        finally:
            # Whatever happened (exit, timeout, cancel, an exception here), nothing of the
            # group survives: the session leader is its id.
            _kill_group(proc.pid)
            proc.wait()
        exit_code = proc.returncode if stop is _Stop.EXITED else None
        wall_s = time.monotonic() - started
        for tail in tails:
            tail.drain()  # what came after the last tick
        return _Run(stop, exit_code, wall_s, tails[0].text(), tails[1].text())


def _close_all(fds: list[int]) -> None:
    """Close the descriptors and empty the list: a second call closes nothing twice."""
    while fds:
        os.close(fds.pop())


def _one_line(text: str) -> str:
    line = " ".join(text.split())
    return line if len(line) <= REASON_CHARS else line[: REASON_CHARS - 3] + "..."


def _lines(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if line.strip()]


def _translator_reason(stdout: str) -> str:
    # The translator prints "Parsing...", then where it was ("Parsing domain", "->Parsing
    # action 'x'", ...), then the reason.
    lines = stdout.splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith("Parsing...")]
    tail = lines[starts[0] + 1:] if starts else lines
    where: list[str] = []
    reason: list[str] = []
    for raw in tail:
        line = raw.strip().removeprefix("->")
        if not line:
            continue
        if line.startswith("Parsing "):
            if "#" not in line:
                where.append(line.removeprefix("Parsing "))
        else:
            reason.append(line)
    text = "; ".join(reason) or "no reason given"
    return _one_line(f"{text} (while parsing {' > '.join(where)})" if where else text)


def _parse_plan(text: str) -> tuple[tuple[str, ...], int | None]:
    steps = tuple(
        " ".join(line.lower().split())
        for line in text.splitlines()
        if line.strip() and not line.lstrip().startswith(";")
    )
    found = _COST_LINE.search(text)
    return steps, int(found.group(1)) if found else None


def _is_python_memory_error(run: _Run) -> bool:
    # An interpreter that cannot even start under the limit dies with exit code 1 before Fast
    # Downward's own handler is in place: a MemoryError, or an OSError ENOMEM from a failed mmap
    # during imports (seen on CI: "[Errno 12] Cannot allocate memory: '.../importlib'").
    return run.exit_code == 1 and any(sign in run.stderr for sign in _PYTHON_OUT_OF_MEMORY)


@dataclass(frozen=True)
class _Verdict:
    outcome: Outcome
    message: str


def _translate_verdict(run: _Run, limits: SolverLimits) -> _Verdict | None:
    """Return why the solve ends after translating, or None to go on to the search."""
    code = run.exit_code
    if run.stop is _Stop.CANCELLED:
        return _Verdict(Outcome.CANCELLED, "cancelled while translating")
    if run.stop is _Stop.TIMED_OUT or code == _TRANSLATE_OUT_OF_TIME:
        return _Verdict(
            Outcome.TIMEOUT,
            f"no plan within the {limits.time_limit_s:g} s time limit: the translator did not "
            "finish grounding the task; give it more time or a smaller problem",
        )
    if code == _SUCCESS:
        return None
    if code == _TRANSLATE_UNSOLVABLE:
        return _Verdict(Outcome.UNSOLVABLE, "proven unsolvable by the translator")
    if code == _TRANSLATE_OUT_OF_MEMORY or _is_python_memory_error(run):
        return _Verdict(
            Outcome.MEMOUT,
            f"the translator ran out of memory (limit {limits.memory_limit_mb} MB)",
        )
    if code == _TRANSLATE_INPUT_ERROR:
        return _Verdict(
            Outcome.INVALID_INPUT,
            f"the translator rejected the PDDL: {_translator_reason(run.stdout)}",
        )
    last = _lines(run.stderr)[-1:] or ["no error output"]
    return _Verdict(
        Outcome.ERROR, _one_line(f"the translator failed (exit code {code}): {last[0]}")
    )


def _search_verdict(run: _Run, config: PlannerConfig, limits: SolverLimits) -> _Verdict:
    code = run.exit_code
    stderr_lines = _lines(run.stderr)
    first = stderr_lines[0] if stderr_lines else "no error output"
    if run.stop is _Stop.CANCELLED:
        return _Verdict(Outcome.CANCELLED, "cancelled while searching")
    if (
        run.stop is _Stop.TIMED_OUT
        or code == _SEARCH_OUT_OF_TIME
        or code == -signal.SIGXCPU
    ):
        return _Verdict(
            Outcome.TIMEOUT,
            f"no plan within the {limits.time_limit_s:g} s time limit ({config.name}); "
            "the problem may be hard rather than wrong: retry with a larger budget",
        )
    if code in _PLAN_FOUND_CODES:
        return _Verdict(Outcome.SOLVED, f"solved by {config.name}")
    if code == _SEARCH_UNSOLVABLE:
        return _Verdict(
            Outcome.UNSOLVABLE,
            "proven unsolvable: no reachable state satisfies the goal",
        )
    if code == _SEARCH_UNSOLVED_INCOMPLETE:
        return _Verdict(
            Outcome.UNSOLVABLE,
            f"no plan found: {config.name}'s search is incomplete and gave up, so the task is "
            "unsolvable as far as we know (not proven)",
        )
    if code == _SEARCH_UNSOLVABLE_WITHIN_BOUND:
        return _Verdict(Outcome.UNSOLVABLE, "no plan within the search's cost bound")
    if code in (_SEARCH_OUT_OF_MEMORY, _SEARCH_OUT_OF_MEMORY_AND_TIME) or (
        _is_python_memory_error(run)
    ):
        return _Verdict(
            Outcome.MEMOUT,
            f"the search ({config.name}) ran out of memory (limit {limits.memory_limit_mb} MB)",
        )
    if code == _SEARCH_UNSUPPORTED:
        return _Verdict(
            Outcome.INVALID_INPUT,
            _one_line(
                f"planner config '{config.name}' does not support this task: {first}; "
                f"choose another config (e.g. {DEFAULT_CONFIG})"
            ),
        )
    if code == _SEARCH_INPUT_ERROR:
        return _Verdict(
            Outcome.INVALID_INPUT,
            _one_line(f"the search rejected the translated task: {'; '.join(stderr_lines)}"),
        )
    if code == -signal.SIGKILL:
        # Not by us (we report those as timeout or cancelled): the hard CPU limit, or the
        # kernel's out-of-memory killer.
        first = "killed by SIGKILL (the CPU limit or the kernel's out-of-memory killer)"
    elif code is not None and code < 0:
        first = f"killed by {_signal_name(-code)}"
    return _Verdict(
        Outcome.ERROR, _one_line(f"the search failed (exit code {code}): {first}")
    )


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return f"signal {number}"


def _tail_text(*parts: str) -> str:
    text = "".join(parts)
    data = text.encode("utf-8", errors="replace")
    if len(data) <= OUTPUT_TAIL_BYTES:
        return text
    return data[-OUTPUT_TAIL_BYTES:].decode("utf-8", errors="ignore")


def _result(
    verdict: _Verdict,
    config: PlannerConfig,
    runs: tuple[_Run, ...],
    *,
    plan: tuple[str, ...] = (),
    cost: int | None = None,
) -> SolveResult:
    translate_s = runs[0].wall_s if runs else 0.0
    search_s = runs[1].wall_s if len(runs) > 1 else 0.0
    return SolveResult(
        outcome=verdict.outcome,
        plan=plan,
        cost=cost,
        config=config.name,
        planner_time_s=translate_s + search_s,
        translate_time_s=translate_s,
        search_time_s=search_s,
        exit_code=runs[-1].exit_code if runs else None,
        message=verdict.message,
        stdout=_tail_text(*(run.stdout for run in runs)),
        stderr=_tail_text(*(run.stderr for run in runs)),
    )


def _solved(
    verdict: _Verdict, config: PlannerConfig, runs: tuple[_Run, _Run], work: Path
) -> SolveResult:
    plan_file = work / "sas_plan"
    if not plan_file.is_file():
        failed = _Verdict(Outcome.ERROR, "the search reported a plan but wrote no plan file")
        return _result(failed, config, runs)
    plan, cost = _parse_plan(plan_file.read_text(encoding="utf-8", errors="replace"))
    if plan:
        shown = f"{len(plan)} steps" + (f", cost {cost}" if cost is not None else "")
        message = f"{verdict.message}: {shown}"
    else:
        message = f"{verdict.message}: the goal already holds in the initial state (empty plan)"
    return _result(_Verdict(Outcome.SOLVED, message), config, runs, plan=plan, cost=cost)


def solve(
    domain_text: str,
    problem_text: str,
    *,
    config: str = DEFAULT_CONFIG,
    limits: SolverLimits = SolverLimits(),  # frozen, so one shared default is safe
    cancel: threading.Event | None = None,
) -> SolveResult:
    """Translate and search; return what happened, never raise for a bad or hard task.

    Raises UnknownPlannerConfigError for an unknown ``config`` and PlannerUnavailableError
    when Fast Downward is not installed or cannot be started.
    """
    chosen = get_config(config)
    paths = planner_paths()
    if cancel is not None and cancel.is_set():
        return _result(_Verdict(Outcome.CANCELLED, "cancelled before the planner started"),
                       chosen, ())
    deadline = time.monotonic() + limits.time_limit_s
    memory = limits.memory_limit_mb * 1024 * 1024
    with work_dir() as work:
        (work / "domain.pddl").write_text(domain_text, encoding="utf-8")
        (work / "problem.pddl").write_text(problem_text, encoding="utf-8")
        translate = _run_component(
            "translate",
            paths.translator_argv(
                memory, math.ceil(limits.time_limit_s),
                "domain.pddl", "problem.pddl", "--sas-file", "output.sas",
            ),
            work=work, stdin_name=None, deadline=deadline, cancel=cancel,
        )
        stopped = _translate_verdict(translate, limits)
        if stopped is not None:
            return _result(stopped, chosen, (translate,))
        cpu_s = max(1, math.ceil(deadline - time.monotonic()))
        search = _run_component(
            "search",
            paths.search_argv(
                memory, cpu_s, "--search", chosen.search, "--internal-plan-file", "sas_plan"
            ),
            work=work, stdin_name="output.sas", deadline=deadline, cancel=cancel,
        )
        verdict = _search_verdict(search, chosen, limits)
        if verdict.outcome is Outcome.SOLVED:
            return _solved(verdict, chosen, (translate, search), work)
        return _result(verdict, chosen, (translate, search))
