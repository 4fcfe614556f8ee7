"""(Whole: the helper's lifecycle and its request protocol share one lock and one state.)

The service's side of the warm translator (``fork_server.py``): start it on first use, hand it
each planner component, and fall back to a cold start whenever it cannot serve.

A solve never depends on the helper's health: a helper that is not there, cannot be started in
time, fails to fork or dies mid-component costs that component a cold start (``process``), a
warning in the log and one count in ``stats().fallbacks``; a dead helper is replaced in the
background. A stopped or hung one is taken for dead when it misses a reply deadline
(``reply_wait``: 0.25 s to 5 s, by the time the component has left) and killed. The helper
is started from a thread of its own that lives as long as this process, because Linux sends
the parent-death signal when the *thread* that forked a child ends (see ``process_guard``); it
stops at interpreter exit and is forgotten in a forked child of this process, which starts its
own.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import logging
import os
import queue
import select
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from subprocess import DEVNULL, Popen  # bound here: tests record the components' Popen only
from typing import Literal

from app.planning.downward.installation import PlannerPaths
from app.planning.downward.process import (
    PipeTail,
    Run,
    Stop,
    await_exit,
    close_all,
    lower_priority,
    run_component,
    search_argv,
    translator_argv,
)

Kind = Literal["translate", "search"]

_log = logging.getLogger(__name__)
_SERVER_SCRIPT = Path(__file__).with_name("fork_server.py")
_TRANSLATOR_MODULE = "fast_downward.translate"
START_TIMEOUT_S = 30.0
"""How long a helper may take to import the translator (a loaded machine, a cold disk)."""
RETRY_AFTER_S = 5.0
"""After a failed start, components go cold this long before another start is tried."""
REPLY_TIMEOUT_S = 5.0
"""A helper that takes longer to fork a child, or to kill one, is taken for hung."""
MIN_REPLY_S = 0.25
"""The shortest reply deadline. A healthy helper answers a fork or a kill in a few ms; one that
does not answer in this is stopped or hung (issue 27, item 7: waiting the full REPLY_TIMEOUT_S
cost a SIGSTOPped helper's solves 5 s of their own time limit, and a 5 s solve its answer)."""
REPLY_SHARE = 0.05
"""Of the time a component has left, what a reply may take (between MIN_REPLY_S and
REPLY_TIMEOUT_S): a short task loses little to a hung helper, a long one waits out a slow fork."""


def reply_wait(deadline: float) -> float:
    """How long to wait for the helper's reply on a component that must end by ``deadline``."""
    left = deadline - time.monotonic()
    return min(REPLY_TIMEOUT_S, max(MIN_REPLY_S, REPLY_SHARE * left))


@dataclass(frozen=True)
class WarmStats:
    """What the service exports about the warm translator."""

    enabled: bool
    running: bool
    """A helper is up and has answered ``ready``."""
    helper_pid: int | None
    starts: int
    """Helpers started so far (the first and every restart)."""
    fallbacks: int
    """Components that ran cold although the warm path was enabled."""


class _HelperLost(Exception):
    """The helper died, hung or refused a component: run it cold."""


class _Helper:
    """One started helper process and its control socket."""

    def __init__(self, process: Popen[bytes], control: socket.socket) -> None:
        self.process = process
        self.control = control
        self.send_lock = threading.Lock()
        self.lost = False

    def submit(self, request: bytes, fds: Sequence[int]) -> None:
        try:
            with self.send_lock:
                socket.send_fds(self.control, [request], list(fds))
        except OSError as err:
            raise _HelperLost(f"the helper takes no request: {err}") from err

    def stop(self, kill: bool) -> None:
        """Close the control socket (the helper then kills its children and exits), or kill it."""
        with contextlib.suppress(OSError):
            self.control.close()
        if kill:
            with contextlib.suppress(ProcessLookupError):
                self.process.kill()


class _Spawner:
    """A thread that lives as long as this process and starts the helpers (see the module doc)."""

    def __init__(self) -> None:
        self._jobs: queue.SimpleQueue[tuple[Callable[[], None], Future[None]]] = (
            queue.SimpleQueue())
        threading.Thread(target=self._work, name="planner-warm-spawner", daemon=True).start()

    def _work(self) -> None:
        while True:
            job, done = self._jobs.get()
            try:
                job()
                done.set_result(None)
            except BaseException as err:  # handed to whoever waits
                done.set_exception(err)

    def submit(self, job: Callable[[], None]) -> Future[None]:
        done: Future[None] = Future()
        self._jobs.put((job, done))
        return done


class WarmTranslator:
    """The helper of this process: started lazily, restarted when lost."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self._lock = threading.Lock()
        self._helper: _Helper | None = None
        self._starting: threading.Event | None = None
        self._retry_at = 0.0
        self._starts = 0
        self._fallbacks = 0
        self._spawner: _Spawner | None = None

    def stats(self) -> WarmStats:
        with self._lock:
            helper = self._helper
            return WarmStats(self.enabled, helper is not None, helper.process.pid if helper else None,
                             self._starts, self._fallbacks)

    def helper(self, paths: PlannerPaths) -> _Helper | None:
        """The helper, ready for a request; None (and a start under way) when there is none."""
        with self._lock:
            if self._helper is not None and not self._helper.lost:
                return self._helper
            self._start_locked(paths)
            return None

    def start(self, paths: PlannerPaths, wait_s: float) -> bool:
        """Start a helper unless one runs, and wait up to ``wait_s`` for it; return whether one
        is ready."""
        with self._lock:
            if self._helper is not None and not self._helper.lost:
                return True
            starting = self._start_locked(paths)
        if starting is None or not starting.wait(wait_s):
            return False
        with self._lock:
            return self._helper is not None

    def fell_back(self, kind: Kind, why: str, *, warn: bool = True) -> None:
        with self._lock:
            self._fallbacks += 1
        if warn:
            _log.warning("warm translator unavailable, the %s runs cold: %s", kind, why)

    def start_failed(self) -> bool:
        """Whether the last start failed (and no new one is under way)."""
        with self._lock:
            return self._starting is None and time.monotonic() < self._retry_at

    def lose(self, helper: _Helper, paths: PlannerPaths) -> None:
        """Forget a helper that died or hung (killing it if need be) and start another."""
        with self._lock:
            if helper.lost:
                return
            helper.lost = True
            if self._helper is helper:
                self._helper = None
            self._start_locked(paths)
        helper.stop(kill=True)
        threading.Thread(target=helper.process.wait, name="planner-warm-reaper",
                         daemon=True).start()

    def shut_down(self) -> None:
        with self._lock:
            helper, self._helper = self._helper, None
            self.enabled = False
        if helper is not None:
            helper.stop(kill=False)
            with contextlib.suppress(Exception):
                helper.process.wait(timeout=2)

    def _start_locked(self, paths: PlannerPaths) -> threading.Event | None:
        if self._starting is not None:
            return self._starting
        if time.monotonic() < self._retry_at:
            return None
        if self._spawner is None:
            self._spawner = _Spawner()
        starting = self._starting = threading.Event()
        self._spawner.submit(lambda: self._start(paths, starting))
        return starting

    def _start(self, paths: PlannerPaths, starting: threading.Event) -> None:
        helper: _Helper | None = None
        try:
            helper = _launch(paths)
        except (OSError, _HelperLost) as err:
            _log.warning("the warm translator did not start (cold starts for %g s): %s",
                         RETRY_AFTER_S, err)
        with self._lock:
            self._starts += helper is not None
            self._helper = helper
            self._starting = None
            if helper is None:
                self._retry_at = time.monotonic() + RETRY_AFTER_S
        starting.set()


def _launch(paths: PlannerPaths) -> _Helper:
    mine, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    try:
        process = Popen(
            [paths.python, "-I", "-S", str(_SERVER_SCRIPT), str(os.getpid()), str(theirs.fileno()),
             str(paths.translator_root), _TRANSLATOR_MODULE],
            stdin=DEVNULL, stdout=DEVNULL, pass_fds=(theirs.fileno(),), start_new_session=True,
        )
    except OSError:
        mine.close()
        raise
    finally:
        theirs.close()
    helper = _Helper(process, mine)
    if _reply(mine, START_TIMEOUT_S) != b"ready":
        helper.stop(kill=True)
        process.wait()
        raise _HelperLost(f"no 'ready' from the helper (exit code {process.returncode})")
    return helper


def _reply(conn: socket.socket, timeout_s: float) -> bytes:
    """The next message on ``conn``; b"" at its end or after ``timeout_s``."""
    if not select.select([conn], [], [], timeout_s)[0]:
        return b""
    try:
        return conn.recv(4096)
    except OSError:
        return b""


def _read_pid(conn: socket.socket) -> int:
    """The pid of the child the helper forked for this component, within the socket's timeout
    (its reply deadline)."""
    answer = _reply(conn, conn.gettimeout() or REPLY_TIMEOUT_S)
    if not answer.startswith(b"pid "):
        raise _HelperLost(f"the helper did not fork: {answer.decode(errors='replace') or 'no reply'}")
    return int(answer.removeprefix(b"pid "))


class _ExitReport:
    """Wakes when the helper reports the child's end; ``code`` is then its exit code.

    The child is watched too (a pidfd works on any process): a child that has ended without a
    report within the reply deadline means a hung helper, found in that time, not at the
    solve's deadline."""

    def __init__(self, conn: socket.socket, pid: int) -> None:
        self.conn = conn
        self.pid = pid
        self.code: int | None = None
        self.helper_gone = False
        self.wait_s = conn.gettimeout() or REPLY_TIMEOUT_S
        self._ended_at: float | None = None
        self._poller = select.poll()
        self._poller.register(conn, select.POLLIN)
        try:
            # Its pid stays its own until the helper reaps it, which is after it ended: reuse
            # in between would need the pid counter to wrap, and the report is queued by then.
            self._pidfd: int | None = os.pidfd_open(pid)
            self._poller.register(self._pidfd, select.POLLIN)
        except OSError:  # gone already: its report is on the way
            self._pidfd = None

    def close(self) -> None:
        if self._pidfd is not None:
            os.close(self._pidfd)
            self._pidfd = None

    def __call__(self, wait_s: float) -> bool:
        events = dict(self._poller.poll(max(1, int(wait_s * 1000))))
        if self.conn.fileno() not in events:
            if self._pidfd is not None and self._pidfd in events:
                self._poller.unregister(self._pidfd)
                self._ended_at = time.monotonic()
            if self._ended_at is not None and time.monotonic() - self._ended_at > self.wait_s:
                self._kill_group()
                raise _HelperLost("the helper did not report the component's end: hung")
            return False
        answer = self.conn.recv(4096)
        if not answer.startswith(b"exit "):
            self.helper_gone = True  # and the child with it (parent-death signal)
            raise _HelperLost("the helper died while the component ran")
        self.code = int(answer.removeprefix(b"exit "))
        return True

    def end(self) -> None:
        """Have the helper kill the child's group and reap it; return once it has."""
        if self.code is not None or self.helper_gone:
            return
        try:
            self.conn.send(b"kill")
        except OSError:
            return  # the helper is gone, and its children with it (parent-death signal)
        answer = _reply(self.conn, self.wait_s)
        if answer.startswith(b"exit "):
            self.code = int(answer.removeprefix(b"exit "))
        elif answer:
            raise _HelperLost(f"unexpected answer from the helper: {answer!r}")
        else:
            self._kill_group()
            raise _HelperLost("the helper did not kill the component in time: hung")

    def _kill_group(self) -> None:
        """Kill the child's group ourselves. Its id is still the child's: a hung helper reaps
        nothing (and the helper's own end, which follows, kills the child by its parent-death
        signal)."""
        self.helper_gone = True  # nothing more to ask of it
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.pid, signal.SIGKILL)


def _run_warm(
    helper: _Helper, kind: Kind, args: Sequence[str], *, work: Path, stdin_name: str | None,
    memory: int, cpu_s: int, deadline: float, cancel: threading.Event | None,
    on_running: Callable[[], None] | None, niceness: int = 0,
) -> Run:
    started = time.monotonic()
    request = json.dumps({
        "kind": kind, "args": list(args), "cwd": str(work), "memory": memory, "cpu": cpu_s,
        "stdin": str(work / stdin_name) if stdin_name is not None else None,
    }).encode()
    with contextlib.ExitStack() as opened:
        write_ends: list[int] = []
        opened.callback(close_all, write_ends)
        tails = (PipeTail.open_pipe(opened, write_ends), PipeTail.open_pipe(opened, write_ends))
        conn, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        opened.callback(conn.close)
        conn.settimeout(reply_wait(deadline))  # the reply deadline, read by _read_pid
        try:
            helper.submit(request, (theirs.fileno(), *write_ends))
        finally:
            # Only the child writes: its exit is then the pipes' end of file.
            theirs.close()
            close_all(write_ends)
        pid = _read_pid(conn)
        lower_priority(pid, niceness)
        report = _ExitReport(conn, pid)
        opened.callback(report.close)
        stop = Stop.TIMED_OUT
        try:
            if on_running is not None:
                on_running()
            stop = await_exit(report, deadline, cancel, tails)
        finally:
            # Whatever happened, nothing of the group survives (the helper kills it before
            # it reaps the leader; a hung one leaves that to _kill_group).
            report.end()
        exit_code = report.code if stop is Stop.EXITED else None
        wall_s = time.monotonic() - started
        for tail in tails:
            tail.drain()
        return Run(stop, exit_code, wall_s, tails[0].text(), tails[1].text())


def run_planner_component(
    kind: Kind, args: Sequence[str], *, paths: PlannerPaths, work: Path, stdin_name: str | None,
    memory: int, cpu_s: int, deadline: float, cancel: threading.Event | None,
    on_running: Callable[[], None] | None = None, niceness: int = 0,
) -> Run:
    """Run the translator or the search binary on ``args`` in ``work`` under the limits: forked
    by the warm helper, or cold when it cannot serve. ``on_running`` is called once the
    component runs in its own process; ``niceness`` is added to its."""
    translator = _translator()
    if translator.enabled:
        helper = translator.helper(paths)
        if helper is None:
            # Never waited for: while one starts (its first use, a restart) components go cold.
            failed = translator.start_failed()
            translator.fell_back(kind, "the helper did not start" if failed else "it is starting",
                                 warn=failed)
        else:
            try:
                argv = (str(paths.search_binary), *args) if kind == "search" else tuple(args)
                return _run_warm(helper, kind, argv, work=work, stdin_name=stdin_name,
                                 memory=memory, cpu_s=cpu_s, deadline=deadline, cancel=cancel,
                                 on_running=on_running, niceness=niceness)
            except _HelperLost as err:
                translator.lose(helper, paths)
                translator.fell_back(kind, str(err))
    if kind == "translate":
        argv = translator_argv(paths, memory, cpu_s, *args)
    else:
        argv = search_argv(paths, memory, cpu_s, *args)
    return run_component(kind, argv, work=work, stdin_name=stdin_name, deadline=deadline,
                         cancel=cancel, on_running=on_running, niceness=niceness)


def supported() -> bool:
    """Whether this platform can run the warm path (Linux with pidfd)."""
    return sys.platform.startswith("linux") and hasattr(os, "pidfd_open")


_state_lock = threading.Lock()
_current: WarmTranslator | None = None


def _translator() -> WarmTranslator:
    global _current
    with _state_lock:
        if _current is None:
            _current = WarmTranslator(supported())
        return _current


def configure(enabled: bool) -> None:
    """Turn the warm path on or off for this process (off stops a running helper)."""
    global _current
    with _state_lock:
        old, _current = _current, WarmTranslator(enabled)
    if old is not None:
        old.shut_down()


def use(enabled: bool) -> None:
    """Set whether this process takes the warm path (``Settings.warm_translator``), where the
    platform supports it; a helper already running stays when the answer does not change."""
    wanted = enabled and supported()
    with _state_lock:
        current = _current
    if current is None or current.enabled != wanted:
        configure(wanted)


def stats() -> WarmStats:
    """The warm translator's state and counters, for the service's metrics."""
    return _translator().stats()


def start(paths: PlannerPaths, wait_s: float = START_TIMEOUT_S) -> bool:
    """Start the helper now rather than on first use (the service's start-up may), waiting up to
    ``wait_s``; return whether it is ready. Solves run cold until it is."""
    translator = _translator()
    return translator.enabled and translator.start(paths, wait_s)


def _at_exit() -> None:
    with _state_lock:
        current = _current
    if current is not None:
        current.shut_down()


def _forget_in_child() -> None:
    # A forked child of this process must not share the parent's helper: the helper's children
    # die with the parent, not with it. Its own starts on first use.
    global _current, _state_lock
    old, _current = _current, None
    _state_lock = threading.Lock()
    if old is not None and old._helper is not None:
        with contextlib.suppress(OSError):
            old._helper.control.close()


atexit.register(_at_exit)
os.register_at_fork(after_in_child=_forget_in_child)
