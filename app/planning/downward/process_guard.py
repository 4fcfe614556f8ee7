"""Keep the planner's processes and work dirs from outliving the process that started them.

``solve`` starts each Fast Downward component in a session of its own, so that a timeout can
kill the whole group; that also frees the component from its parent's fate. Two guards bind it
again:

* ``PARENT_DEATH_BOOT``, Python source that the components' boot scripts run first, asks Linux
  to SIGKILL the component when its parent dies (``prctl(PR_SET_PDEATHSIG)``), then exits at
  once if the parent died before that request. The kernel sends the signal when the *thread*
  that forked the child ends, not only the process: ``solve`` forks each component from the
  thread that then waits for it and kills its group before returning, so that thread always
  outlives the component and the signal comes only when the whole process dies (SIGKILL, the
  out-of-memory killer, a crash). Whatever forks planners for a longer time (a fork server)
  must likewise be forked from a thread that lives as long as it does.
* ``work_dir`` makes each solve's temporary directory, named ``duplex-fd-<pid>-...`` after the
  process that owns it and locked (``flock``) by it while the solve runs;
  ``sweep_stale_work_dirs`` removes those whose lock nobody holds, the dirs of solves whose
  process died. The lock decides, not the pid: the kernel drops it when its holder dies however
  it dies, it cannot mistake a reused pid for the owner, and it holds between pid namespaces
  (two containers sharing one /tmp).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

WORK_DIR_PREFIX = "duplex-fd-"
# Only names with the owner's pid: a dir of an older version (``duplex-fd-<random>``, never
# locked) may belong to a live solve, and is left alone.
_LOCKED_NAME = re.compile(rf"{re.escape(WORK_DIR_PREFIX)}[0-9]+-")

PARENT_DEATH_BOOT = """\
def _die_with_parent(parent):
    if not sys.platform.startswith("linux"):
        return
    try:  # the bare _ctypes: importing ctypes adds several ms to every planner start
        import _ctypes
        class _Call(_ctypes.CFuncPtr):
            _flags_ = _ctypes.FUNCFLAG_CDECL
        prctl = _Call(_ctypes.dlsym(_ctypes.dlopen(None), "prctl"))
    except (ImportError, AttributeError, OSError):
        import ctypes
        prctl = ctypes.CDLL(None).prctl
    # PR_SET_PDEATHSIG (1) with SIGKILL (9); refused (a seccomp filter), the CPU limit is left.
    prctl(1, 9)
    if os.getppid() != parent:  # orphaned before the request took effect
        os._exit(1)
_die_with_parent(int(sys.argv.pop(1)))
"""
"""Boot-script source: needs ``os`` and ``sys`` imported, takes the parent's pid from
``sys.argv[1]`` (see ``parent_argument``) and removes it."""


def parent_argument() -> str:
    """The argument ``PARENT_DEATH_BOOT`` expects in a child of this process."""
    return str(os.getpid())


@contextlib.contextmanager
def work_dir() -> Iterator[Path]:
    """Make a fresh temporary directory, held for as long as the block runs, then remove it."""
    # Made under a hidden name and renamed once locked: the sweep never sees it unlocked.
    made = Path(tempfile.mkdtemp(prefix=f".{WORK_DIR_PREFIX}{os.getpid()}-"))
    work = made
    lock = os.open(made, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    try:
        # No flock on this file system: it keeps the hidden name, which the sweep passes over.
        with contextlib.suppress(OSError):
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            held = made.with_name(made.name.removeprefix("."))
            os.rename(made, held)
            work = held
        yield work
    finally:
        shutil.rmtree(work, ignore_errors=True)
        os.close(lock)  # only now: a sweep must not take a dir that is being removed


def sweep_stale_work_dirs(root: Path | None = None) -> list[Path]:
    """Remove the work dirs in ``root`` (default: the temporary directory) that no live
    process holds, and return them. Dirs of other users and anything not a plain directory
    (a symlink) are left alone."""
    base = Path(tempfile.gettempdir()) if root is None else root
    try:
        names = sorted(entry.name for entry in os.scandir(base)
                       if _LOCKED_NAME.match(entry.name))
    except OSError:
        return []
    return [base / name for name in names if _remove_unless_held(base / name)]


def _remove_unless_held(path: Path) -> bool:
    try:
        fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC)
    except OSError:  # gone meanwhile, a symlink, or not a directory
        return False
    try:
        if os.fstat(fd).st_uid != os.geteuid():
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # held: its solve is running
            return False
        # Removed under our lock, so a second sweeping process skips it meanwhile.
        shutil.rmtree(path, ignore_errors=True)
        return not os.path.lexists(path)
    finally:
        os.close(fd)
