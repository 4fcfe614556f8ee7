"""Where a solve's work dir goes (issue 27, item 4): /dev/shm unless a temporary directory was
chosen, and a call of ``tempfile.gettempdir()`` (the start-up sweep's) is no choice."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

from app.planning.downward.process_guard import (
    RAM_DIR,
    sweep_stale_work_dirs,
    temp_dir_chosen,
    work_dir,
    work_root,
)

MEMORY = 2048 * 1024 * 1024
"""The planner's default memory limit: what ``solve`` asks /dev/shm to have free."""


def _ram_has_room(min_free_bytes: int) -> bool:
    try:
        free = os.statvfs(RAM_DIR)
    except OSError:
        return False
    return os.access(RAM_DIR, os.W_OK | os.X_OK) and free.f_bavail * free.f_frsize >= min_free_bytes


needs_ram = pytest.mark.skipif(not _ram_has_room(MEMORY), reason="no /dev/shm with 2 GiB free")


@pytest.fixture
def no_temp_choice(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("TMPDIR", "TEMP", "TMP"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr(tempfile, "tempdir", None)


@needs_ram
def test_the_start_up_sweep_leaves_work_dirs_on_dev_shm(no_temp_choice: None) -> None:
    sweep_stale_work_dirs()  # what the API and the workers do first
    assert tempfile.tempdir is not None  # gettempdir() cached its own pick
    assert not temp_dir_chosen()
    assert work_root(MEMORY) == RAM_DIR
    with work_dir(MEMORY) as work:
        assert work.parent == RAM_DIR


@needs_ram
def test_any_call_of_gettempdir_is_no_choice(no_temp_choice: None) -> None:
    tempfile.gettempdir()
    assert work_root(MEMORY) == RAM_DIR


def test_an_explicit_temp_dir_wins(no_temp_choice: None, tmp_path: Path,
                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    assert temp_dir_chosen() and work_root(MEMORY) == tmp_path
    monkeypatch.setattr(tempfile, "tempdir", None)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    assert temp_dir_chosen() and work_root(MEMORY) == tmp_path


def test_a_full_dev_shm_is_passed_over(no_temp_choice: None) -> None:
    assert work_root(min_free_bytes=1 << 62) == Path(tempfile.gettempdir())
