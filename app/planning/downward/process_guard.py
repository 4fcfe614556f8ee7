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


RAM_DIR = Path("/dev/shm")
"""Where work dirs go when no temporary directory is set: making and removing a dir on a disk
file system costs ms under load (its journal), on this tmpfs a tenth (perf/RESULTS.md)."""


_TEMP_ENV = ("TMPDIR", "TEMP", "TMP")
# Where ``tempfile.gettempdir()`` caches its own pick without those variables (the documented
# search: /tmp, /var/tmp, /usr/tmp, the current folder). Any call of it, such as the start-up
# sweep's, fills ``tempfile.tempdir`` with one of these: that is no choice (issue 27, item 4).
_DEFAULT_TEMP_DIRS = ("/tmp", "/var/tmp", "/usr/tmp")


def temp_dir_chosen() -> bool:
    """Whether a temporary directory was chosen: ``TMPDIR``/``TEMP``/``TMP``, or
    ``tempfile.tempdir`` set to a folder other than the one ``gettempdir()`` picks by itself."""
    if any(os.environ.get(name) for name in _TEMP_ENV):
        return True
    chosen = tempfile.tempdir
    if chosen is None:
        return False
    picked = os.path.normpath(os.fsdecode(chosen))
    return picked not in _DEFAULT_TEMP_DIRS and picked != os.path.abspath(os.curdir)


def work_root(min_free_bytes: int = 0) -> Path:
    """The folder for work dirs: the temporary directory when one is chosen (see
    ``temp_dir_chosen``), else ``RAM_DIR`` if it is writable with ``min_free_bytes`` free
    (a small container /dev/shm is passed over), else the default temporary directory."""
    if not temp_dir_chosen():
        try:
            free = os.statvfs(RAM_DIR)
            if os.access(RAM_DIR, os.W_OK | os.X_OK) and free.f_bavail * free.f_frsize >= min_free_bytes:
                return RAM_DIR
        except OSError:
            pass
    return Path(tempfile.gettempdir())


@contextlib.contextmanager
def work_dir(min_free_bytes: int = 0) -> Iterator[Path]:
    """Make a fresh temporary directory in ``work_root(min_free_bytes)``, held for as long as
    the block runs, then remove it."""
    # Made under a hidden name and renamed once locked: the sweep never sees it unlocked.
    made = Path(tempfile.mkdtemp(prefix=f".{WORK_DIR_PREFIX}{os.getpid()}-",
                                 dir=work_root(min_free_bytes)))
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
    """Remove the work dirs in ``root`` (default: the temporary directory and ``work_root()``) that no live
    process holds, and return them. Dirs of other users and anything not a plain directory
    (a symlink) are left alone."""
    if root is None:
        roots = dict.fromkeys((Path(tempfile.gettempdir()), work_root()))
        return [path for base in roots for path in sweep_stale_work_dirs(base)]
    try:
        names = sorted(entry.name for entry in os.scandir(root)
                       if _LOCKED_NAME.match(entry.name))
    except OSError:
        return []
    return [root / name for name in names if _remove_unless_held(root / name)]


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
