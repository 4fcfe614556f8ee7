"""The planner's child processes: how one is started, limited, watched, stopped and heard.

Each component runs in a fresh temporary directory, in its own session (so its own process
group: on timeout or cancel we kill the whole group, never just the leader), under an address
space limit, a CPU-time limit and our wall-clock deadline. For the search the CPU limit is the
planner's own graceful time limit; for both it is a backstop. Should this process die, a
parent-death signal kills both at once (see ``process_guard``). Output comes back through pipes,
of which only the tail is kept.
"""

from __future__ import annotations

import contextlib
import enum
import fcntl
import math
import os
import select
import signal
import subprocess
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from app.planning.downward.installation import PlannerPaths
from app.planning.downward.process_guard import PARENT_DEATH_BOOT, parent_argument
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

# Planner processes yield the CPU to the service's own threads: on a machine whose cores the
# planners fill, a request's database and HTTP work would otherwise wait behind the searches.
PLANNER_NICENESS = 5
# What the search's launcher exits with when it cannot exec the binary (Fast Downward's codes).
SEARCH_OUT_OF_MEMORY = 22
DRIVER_CRITICAL_ERROR = 35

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
    os._exit({SEARCH_OUT_OF_MEMORY} if out_of_memory else {DRIVER_CRITICAL_ERROR})
"""


@dataclass(frozen=True)
class SolverLimits:
    time_limit_s: float = 10.0
    """Wall-clock budget of translate and search together."""
    memory_limit_mb: int = 2048
    """Address-space limit of each component."""
    extra_niceness: int = 0
    """Added to the planner's niceness: a background search yields the CPU to first plans."""

    def __post_init__(self) -> None:
        if not 0 <= self.extra_niceness <= 19:
            raise ValueError(f"extra_niceness must be 0 to 19, got {self.extra_niceness}")
        if not self.time_limit_s > 0 or math.isinf(self.time_limit_s):
            raise ValueError(f"time_limit_s must be a positive number, got {self.time_limit_s}")
        if self.memory_limit_mb <= 0:
            raise ValueError(f"memory_limit_mb must be positive, got {self.memory_limit_mb}")


def translator_argv(paths: PlannerPaths, memory_bytes: int, cpu_s: int, *args: str) -> tuple[str, ...]:
    """Return the command that runs the translator on ``args`` under the limits, as a child of
    this process (it dies with it)."""
    boot = (paths.python, "-I", "-S", "-c", _TRANSLATE_BOOT, parent_argument())
    return (*boot, str(memory_bytes), str(cpu_s), str(paths.translator_root), *args)


def search_argv(paths: PlannerPaths, memory_bytes: int, cpu_s: int, *args: str) -> tuple[str, ...]:
    """Return the command that runs the search binary on ``args`` under the limits, as a child
    of this process (it dies with it)."""
    boot = (paths.python, "-I", "-S", "-c", _SEARCH_BOOT, parent_argument())
    return (*boot, str(memory_bytes), str(cpu_s), str(paths.search_binary), *args)


class Stop(enum.Enum):
    EXITED = "exited"
    TIMED_OUT = "timed_out"
    CANCELLED = "cancelled"


@dataclass(frozen=True)
class Run:
    """One component's run: how it ended, its exit code (None if we killed it), its output."""

    stop: Stop
    exit_code: int | None
    wall_s: float
    stdout: str
    stderr: str


def kill_group(pgid: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(pgid, signal.SIGKILL)


class PipeTail:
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
    def open_pipe(cls, opened: contextlib.ExitStack, write_ends: list[int]) -> PipeTail:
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


def await_exit(
    exited: Callable[[float], bool],
    deadline: float,
    cancel: threading.Event | None,
    tails: tuple[PipeTail, ...],
) -> Stop:
    """Wait until ``exited(wait_s)`` (which may block up to ``wait_s``) says the child ended,
    the deadline passes or ``cancel`` is set, reading the output on each tick."""
    while True:
        for tail in tails:
            tail.drain()
        if cancel is not None and cancel.is_set():
            return Stop.CANCELLED
        left = deadline - time.monotonic()
        if left <= 0:
            return Stop.TIMED_OUT
        if exited(min(left, POLL_S)):
            return Stop.EXITED


class _ExitWatch:
    """Says whether a child of this process has exited, without reaping it, so its group id
    stays taken (by the zombie leader) until we have killed the group: it can never name
    another process's group."""

    def __init__(self, pid: int) -> None:
        self.pid = pid
        self._backoff = 0.001
        try:
            self.pidfd: int | None = os.pidfd_open(pid)
        except (AttributeError, OSError):  # not Linux >= 5.3, or a sandbox forbids it
            self.pidfd = None
        self._poller = select.poll()
        if self.pidfd is not None:
            self._poller.register(self.pidfd, select.POLLIN)

    def __call__(self, wait_s: float) -> bool:
        if self.pidfd is not None:
            return bool(self._poller.poll(math.ceil(wait_s * 1000)))
        if os.waitid(os.P_PID, self.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None:
            return True
        # No exit event to wake us: look again on a growing interval.
        self._backoff = min(self._backoff * 2, wait_s)
        time.sleep(self._backoff)
        return False

    def close(self) -> None:
        if self.pidfd is not None:
            os.close(self.pidfd)
            self.pidfd = None


def lower_priority(pid: int, niceness: int) -> None:
    """Add ``niceness`` to the running process ``pid``'s (nothing when it is gone already)."""
    if niceness:
        with contextlib.suppress(OSError):
            os.setpriority(os.PRIO_PROCESS, pid, os.getpriority(os.PRIO_PROCESS, pid) + niceness)


def run_component(
    name: str,
    argv: tuple[str, ...],
    *,
    work: Path,
    stdin_name: str | None,
    deadline: float,
    cancel: threading.Event | None,
    on_running: Callable[[], None] | None = None,
    niceness: int = 0,
) -> Run:
    """Run ``argv`` (a fresh process) in ``work`` until it exits, the deadline or ``cancel``.
    ``on_running`` is called once the process is started; ``niceness`` is added to its."""
    started = time.monotonic()
    stdin_path = work / stdin_name if stdin_name is not None else os.devnull
    with contextlib.ExitStack() as opened:
        stdin = opened.enter_context(open(stdin_path, "rb"))
        write_ends: list[int] = []
        opened.callback(close_all, write_ends)
        tails = (PipeTail.open_pipe(opened, write_ends), PipeTail.open_pipe(opened, write_ends))
        try:
            proc = subprocess.Popen(
                argv, cwd=work, stdin=stdin, stdout=write_ends[0], stderr=write_ends[1],
                start_new_session=True,
            )
        except OSError as err:  # no interpreter, no fork (process or memory limits)
            raise PlannerUnavailableError(f"cannot start the {name}: {err}") from err
        finally:
            # Only the child writes: its exit is then the pipes' end of file.
            close_all(write_ends)
        lower_priority(proc.pid, niceness)
        stop = Stop.TIMED_OUT
        watch = _ExitWatch(proc.pid)
        try:
            if on_running is not None:
                on_running()
            stop = await_exit(watch, deadline, cancel, tails)
        finally:
            watch.close()
            # Whatever happened (exit, timeout, cancel, an exception here), nothing of the
            # group survives: the session leader is its id.
            kill_group(proc.pid)
            proc.wait()
        exit_code = proc.returncode if stop is Stop.EXITED else None
        wall_s = time.monotonic() - started
        for tail in tails:
            tail.drain()  # what came after the last tick
        return Run(stop, exit_code, wall_s, tails[0].text(), tails[1].text())


def close_all(fds: list[int]) -> None:
    """Close the descriptors and empty the list: a second call closes nothing twice."""
    while fds:
        os.close(fds.pop())
