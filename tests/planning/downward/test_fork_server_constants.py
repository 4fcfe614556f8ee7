"""The warm translator's helper (``fork_server.py``) runs on the standard library alone, so it
keeps its own copies of constants the service's cold path defines: they must stay equal, or a
warm start would differ from a cold one (priority, exit codes, the parent-death request)."""

from __future__ import annotations

import signal

from app.planning.downward import fork_server, process
from app.planning.downward.exitcodes import SEARCH_OUT_OF_MEMORY_AND_TIME
from app.planning.downward.process_guard import PARENT_DEATH_BOOT


def test_the_helpers_copies_equal_the_cold_paths_constants() -> None:
    assert fork_server._NICENESS == process.PLANNER_NICENESS
    assert fork_server._SEARCH_OUT_OF_MEMORY == process.SEARCH_OUT_OF_MEMORY
    assert fork_server._CRITICAL_ERROR == process.DRIVER_CRITICAL_ERROR
    # The exit codes a child that cannot start uses are codes the outcome mapping reads so.
    assert fork_server._SEARCH_OUT_OF_MEMORY != SEARCH_OUT_OF_MEMORY_AND_TIME


def test_the_helper_asks_for_the_parent_death_signal_as_the_cold_boot_does() -> None:
    assert f"prctl({fork_server._PR_SET_PDEATHSIG}, {int(signal.SIGKILL)})" in PARENT_DEATH_BOOT


def test_the_component_names_are_the_ones_the_process_sweeps_look_for() -> None:
    assert fork_server.CHILD_NAMES == {"translate": b"fd-translate", "search": b"fd-search"}
    # prctl(PR_SET_NAME) keeps 15 bytes and a NUL: a longer name would be cut.
    assert all(len(name) <= 15 for name in (fork_server.HELPER_NAME,
                                            *fork_server.CHILD_NAMES.values()))
