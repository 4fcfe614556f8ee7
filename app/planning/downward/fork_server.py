"""The warm translator: a helper process that imports Fast Downward's translator once and forks a
child per planner component, so a solve pays neither an interpreter start nor the imports.

It runs as a script (``python -I -S fork_server.py PARENT_PID CONTROL_FD ROOT MODULE``), on the
standard library and the translator only: it imports nothing of ``app``. ``warm.py`` is the
service's side. The protocol, over ``SOCK_SEQPACKET`` sockets:

* on the control socket the service sends one request a component (JSON) with three descriptors:
  the component's own socket and the write ends of its stdout and stderr pipes; the helper
  answers ``ready`` once, after its imports;
* on the component's socket the helper answers ``pid N`` once the child is forked (``error ...``
  if it cannot be), then ``exit CODE`` (``subprocess`` convention: ``-N`` for a signal) once it
  has ended; the service sends ``kill`` (or closes the socket) to have it killed first.

The child keeps every guarantee of a cold start: its own session and so process group (killed
whole before the leader is reaped, so its id never names a stranger's group), the address-space
and CPU limits, a parent-death signal, a lower priority. It translates (or execs the search) in
the child only, after the fork: nothing a translation leaves in the translator's modules reaches
the next one. The helper dies with the service (parent-death signal, and the control socket's end
of file); its children die with it.
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import importlib.util
import json
import os
import resource
import select
import signal
import socket
import sys
import traceback
import types
from dataclasses import dataclass
from typing import Any

_PR_SET_PDEATHSIG = 1
_PR_SET_NAME = 15
_MAX_FDS = 3
_MESSAGE_BYTES = 64 * 1024
_NICENESS = 5  # PLANNER_NICENESS of process.py
# What a child exits with when it cannot even get going (see exitcodes: 22 is the search's
# out-of-memory code, 35 the driver's critical error; 1 is an interpreter's failed start).
_SEARCH_OUT_OF_MEMORY = 22
_CRITICAL_ERROR = 35
HELPER_NAME = b"fd-warm"
CHILD_NAMES = {"translate": b"fd-translate", "search": b"fd-search"}

_libc = ctypes.CDLL(None, use_errno=True)


def _prctl(option: int, value: int | bytes) -> None:
    _libc.prctl(option, value, 0, 0, 0)


@dataclass
class _Child:
    pid: int
    pidfd: int
    conn: socket.socket


class _Server:
    def __init__(self, parent: int, control: socket.socket, main_code: types.CodeType,
                 main_file: str) -> None:
        self.parent = parent
        self.helper_pid = os.getpid()
        self.control = control
        self.main_code = main_code
        self.main_file = main_file
        self.poller = select.poll()
        self.by_fd: dict[int, _Child] = {}
        self.poller.register(control.fileno(), select.POLLIN)

    def serve(self) -> None:
        self.control.send(b"ready")
        while True:
            for fd, _ in self.poller.poll():
                if fd == self.control.fileno():
                    if not self._take_request():
                        self._shut_down()
                        return
                elif fd in self.by_fd:
                    self._finish(self.by_fd[fd])

    def _take_request(self) -> bool:
        try:
            data, fds, _, _ = socket.recv_fds(self.control, _MESSAGE_BYTES, _MAX_FDS)
        except OSError:
            return False
        if not data:
            return False  # the service closed its end: it is gone or shutting down
        if len(fds) != 3:
            for fd in fds:
                os.close(fd)
            return True
        conn = socket.socket(fileno=fds[0])
        try:
            request = json.loads(data)
            sys.stdout.flush()
            sys.stderr.flush()
            pid = os.fork()
        except (OSError, ValueError) as err:  # no fork (process or memory limits), a bad request
            for fd in fds[1:]:
                os.close(fd)
            _send(conn, f"error {err}".encode())
            conn.close()
            return True
        if pid == 0:
            self._become_child(request, fds[1], fds[2])  # never returns
        os.close(fds[1])
        os.close(fds[2])
        try:
            pidfd = os.pidfd_open(pid)
        except OSError as err:  # out of descriptors: the child is not watched, so not run
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            _send(conn, f"error {err}".encode())
            conn.close()
            return True
        child = _Child(pid, pidfd, conn)
        _send(conn, f"pid {pid}".encode())
        self.by_fd[pidfd] = child
        self.poller.register(pidfd, select.POLLIN)
        self.by_fd[conn.fileno()] = child
        self.poller.register(conn.fileno(), select.POLLIN)
        return True

    def _finish(self, child: _Child) -> None:
        """The child exited, or the service asked for its end (``kill`` or a closed socket):
        kill its whole group while the zombie leader still holds the id, reap it, report."""
        with contextlib.suppress(ProcessLookupError):
            os.killpg(child.pid, signal.SIGKILL)
        # The leader too: forked a moment ago, it may not have made its own group yet.
        os.kill(child.pid, signal.SIGKILL)
        _, status = os.waitpid(child.pid, 0)
        # Read what the service sent (``kill``): a socket closed on unread data resets the
        # peer's, which would lose this report.
        child.conn.setblocking(False)
        with contextlib.suppress(OSError):
            while child.conn.recv(64):
                pass
        child.conn.setblocking(True)
        _send(child.conn, f"exit {os.waitstatus_to_exitcode(status)}".encode())
        for fd in (child.pidfd, child.conn.fileno()):
            if fd in self.by_fd:
                self.poller.unregister(fd)
                del self.by_fd[fd]
        os.close(child.pidfd)
        child.conn.close()

    def _shut_down(self) -> None:
        for child in list({id(c): c for c in self.by_fd.values()}.values()):
            self._finish(child)

    def _become_child(self, request: dict[str, Any], out_fd: int, err_fd: int) -> None:
        code = 1
        try:
            code = self._child_main(request, out_fd, err_fd)
        except SystemExit as stop:
            code = _exit_code(stop)
        except BaseException as err:  # whatever it is, the child must end here
            _report(err)
            code = 1
        finally:
            for stream in (sys.stdout, sys.stderr):
                with contextlib.suppress(BaseException):  # a closed pipe, no memory: exit anyway
                    stream.flush()
            os._exit(code)

    def _child_main(self, request: dict[str, Any], out_fd: int, err_fd: int) -> int:
        os.setsid()
        _prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != self.helper_pid:  # the helper died before the request took effect
            return 1
        kind = request["kind"]
        _prctl(_PR_SET_NAME, CHILD_NAMES[kind])
        os.chdir(request["cwd"])
        stdin = os.open(request.get("stdin") or os.devnull, os.O_RDONLY)
        for fd, target in ((stdin, 0), (out_fd, 1), (err_fd, 2)):
            os.dup2(fd, target)
        _close_from(3)  # the helper's sockets and the other components' descriptors
        os.nice(_NICENESS)
        _cap(resource.RLIMIT_AS, request["memory"], request["memory"])
        # Soft limit: SIGXCPU, which the translator turns into exit code 21 and the search into
        # 23; the hard one kills a second later should that not happen.
        _cap(resource.RLIMIT_CPU, request["cpu"], request["cpu"] + 1)
        args = [str(arg) for arg in request["args"]]
        if kind == "search":
            try:
                os.execv(args[0], args)
            except (OSError, MemoryError) as err:
                sys.stderr.write(f"cannot start the search binary: {err!r}\n")
                out_of_memory = isinstance(err, MemoryError) or getattr(err, "errno", None) == 12
                return _SEARCH_OUT_OF_MEMORY if out_of_memory else _CRITICAL_ERROR
        sys.argv = [self.main_file, *args]
        main = types.ModuleType("__main__")
        main.__file__ = self.main_file
        main.__package__ = "fast_downward.translate"
        sys.modules["__main__"] = main
        exec(self.main_code, main.__dict__)
        return 0


def _close_from(lowest: int) -> None:
    for name in os.listdir("/proc/self/fd"):
        if int(name) >= lowest:
            with contextlib.suppress(OSError):  # the listing's own descriptor, closed already
                os.close(int(name))


def _cap(kind: int, soft: int, hard: int) -> None:
    ceiling = resource.getrlimit(kind)[1]
    if ceiling != resource.RLIM_INFINITY:
        soft, hard = min(soft, ceiling), min(hard, ceiling)
    resource.setrlimit(kind, (soft, hard))


def _exit_code(stop: SystemExit) -> int:
    if stop.code is None:
        return 0
    if isinstance(stop.code, int):
        return stop.code
    print(stop.code, file=sys.stderr)
    return 1


def _report(err: BaseException) -> None:
    try:
        traceback.print_exc()
    except BaseException:  # no memory left for a traceback: say what it was
        os.write(2, f"{type(err).__name__}: {err}\n".encode(errors="replace"))


def _send(conn: socket.socket, data: bytes) -> None:
    with contextlib.suppress(OSError):  # the service gave up on this component already
        conn.send(data)


def main(argv: list[str]) -> int:
    parent, control_fd, root, module = int(argv[1]), int(argv[2]), argv[3], argv[4]
    _prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # orphaned before the request took effect
        return 1
    _prctl(_PR_SET_NAME, HELPER_NAME)
    control = socket.socket(fileno=control_fd)
    # A child's end is seen through its pidfd (Linux 5.3): without one, refuse to serve.
    os.close(os.pidfd_open(os.getpid()))
    sys.path.insert(0, root)
    # The imports the translator's __main__ makes, done once here; its code runs in each child.
    __import__(f"{module}.main")
    __import__(f"{module}.options")
    spec = importlib.util.find_spec(f"{module}.__main__")
    if spec is None or spec.loader is None or spec.origin is None:
        raise SystemExit(f"no {module}.__main__ under {root}")
    code = spec.loader.get_code(f"{module}.__main__")  # type: ignore[attr-defined]
    gc.collect()
    gc.freeze()  # what is imported stays out of the children's collections: fewer copied pages
    server = _Server(parent, control, code, spec.origin)
    server.serve()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
