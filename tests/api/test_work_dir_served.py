"""A served solve works in /dev/shm when it has room and no temporary directory is set (issue 27,
item 4: the start-up sweep's ``gettempdir()`` used to send every work dir to disk).

The dir lives only as long as the solve, so it is seen through inotify, not by looking: the
kernel queues the creation event, whatever the timing."""

from __future__ import annotations

import ctypes
import os
import struct
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import Server, start_server
from support.api import P02_PROBLEM

from app.planning.downward.process_guard import RAM_DIR, WORK_DIR_PREFIX

_IN_NONBLOCK = os.O_NONBLOCK
_IN_CREATE = 0x100
_IN_MOVED_TO = 0x80
_EVENT = struct.Struct("iIII")  # wd, mask, cookie, len; then the name


def _ram_has_room() -> bool:
    try:
        free = os.statvfs(RAM_DIR)
    except OSError:
        return False
    return os.access(RAM_DIR, os.W_OK | os.X_OK) and free.f_bavail * free.f_frsize >= 2 << 30


pytestmark = pytest.mark.skipif(not _ram_has_room(),
                                reason="no writable /dev/shm with the planner's 2 GiB free")


class _Created:
    """The names made in (or renamed into) a folder since this was opened."""

    def __init__(self, folder: Path) -> None:
        libc = ctypes.CDLL(None, use_errno=True)
        self.fd = libc.inotify_init1(_IN_NONBLOCK | os.O_CLOEXEC)
        if self.fd < 0:
            pytest.skip(f"no inotify: {os.strerror(ctypes.get_errno())}")
        if libc.inotify_add_watch(self.fd, os.fsencode(folder), _IN_CREATE | _IN_MOVED_TO) < 0:
            os.close(self.fd)
            pytest.skip(f"cannot watch {folder}: {os.strerror(ctypes.get_errno())}")

    def names(self) -> list[str]:
        found: list[str] = []
        while True:
            try:
                data = os.read(self.fd, 64 * 1024)
            except BlockingIOError:
                return found
            at = 0
            while at < len(data):
                _, _, _, size = _EVENT.unpack_from(data, at)
                at += _EVENT.size
                found.append(data[at:at + size].rstrip(b"\0").decode())
                at += size


@pytest.fixture
def server(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Server]:
    for name in ("TMPDIR", "TEMP", "TMP"):
        monkeypatch.delenv(name, raising=False)  # launch_server hands on os.environ
    srv = start_server(tmp_path, database_url=f"sqlite+aiosqlite:///{tmp_path / 'duplex.db'}")
    yield srv
    srv.stop()


def test_a_served_solve_works_in_dev_shm(server: Server) -> None:
    assert "TMPDIR" not in server.env
    created = _Created(RAM_DIR)
    try:
        with server.client() as client:
            answer = client.post("/v1/solve", json={"domain": "blocksworld",
                                                    "problem_pddl": P02_PROBLEM})
        assert answer.status_code == 200 and answer.json()["status"] == "solved", answer.text
        mine = f"{WORK_DIR_PREFIX}{server.process.pid}-"
        names = created.names()
        assert any(name.startswith(mine) for name in names), names
    finally:
        os.close(created.fd)
