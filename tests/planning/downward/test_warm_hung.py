"""A hung warm-translator helper (SIGSTOP) is found within its reply deadline, its component runs
cold in the time left, and the helper is replaced (issue 27, item 7: a stopped helper used to
cost every solve 5 s of its own limit, and a 5 s solve its answer)."""

from __future__ import annotations

import contextlib
import os
import signal
import statistics
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from support.slow import wait_for
from support.tasks import TOKENS_DOMAIN

from app.planning.downward import warm
from app.planning.downward.solve import Outcome, SolverLimits, planner_paths, solve

# Latency asserted with little slack: run alone, after ./test's parallel part.
pytestmark = pytest.mark.serial

PROBLEM = """
(define (problem use-3-3) (:domain tokens)
  (:objects t0 t1 t2 - token s0 s1 s2 - slot)
  (:init (has t0) (has t1) (has t2) (free s0) (free s1) (free s2))
  (:goal (and (filled s0) (filled s1) (filled s2))))
"""
LIMITS = SolverLimits(time_limit_s=5)
EXTRA_S = 1.0
"""What a stopped helper may add to a solve: its reply deadline (0.25 s here) and cold starts."""


def _children() -> set[int]:
    mine = str(os.getpid())
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            with contextlib.suppress(OSError):
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
                if fields[1] == mine:  # the parent's pid, after the state
                    found.add(int(entry.name))
    return found


def _timed_solve() -> tuple[float, Outcome]:
    started = time.monotonic()
    result = solve(TOKENS_DOMAIN, PROBLEM, limits=LIMITS)
    return time.monotonic() - started, result.outcome


@pytest.fixture
def helper() -> Iterator[float]:
    """A running helper; yields a warm solve's usual time. The warm path is as it was after."""
    enabled = warm.stats().enabled
    warm.configure(True)
    assert warm.start(planner_paths())
    times = [_timed_solve()[0] for _ in range(3)]
    yield statistics.median(times)
    warm.configure(enabled)


def _replaced(old: int) -> None:
    wait_for(lambda: not Path(f"/proc/{old}").exists(), 10, "the stopped helper lives on")
    wait_for(lambda: warm.stats().running, 30, "no new helper started")
    new = warm.stats().helper_pid
    assert new is not None and new != old
    wait_for(lambda: _children() == {new}, 10, "a process other than the new helper is left")


def test_a_stopped_helper_costs_a_solve_its_reply_deadline_not_its_limit(helper: float) -> None:
    old = warm.stats().helper_pid
    assert old is not None
    before = warm.stats().fallbacks
    os.kill(old, signal.SIGSTOP)
    try:
        took, outcome = _timed_solve()
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(old, signal.SIGCONT)  # should the fix not have killed it
    assert outcome is Outcome.SOLVED
    assert took < helper + EXTRA_S, (took, helper)
    assert warm.stats().fallbacks > before
    _replaced(old)
    assert _timed_solve()[1] is Outcome.SOLVED
    assert warm.stats().fallbacks in {before + 1, before + 2}  # the new helper serves


def test_a_helper_stopped_mid_component_is_found_when_the_component_ends(
    helper: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    old = warm.stats().helper_pid
    assert old is not None
    forked: list[int] = []
    real_read_pid = warm._read_pid

    def stop_the_helper_once_the_translator_runs(conn: Any) -> int:
        pid = real_read_pid(conn)
        forked.append(pid)
        if len(forked) == 1:
            os.kill(old, signal.SIGSTOP)  # the child runs on and ends; no report comes
        return pid

    monkeypatch.setattr(warm, "_read_pid", stop_the_helper_once_the_translator_runs)
    try:
        took, outcome = _timed_solve()
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(old, signal.SIGCONT)
    assert outcome is Outcome.SOLVED
    assert took < helper + EXTRA_S, (took, helper)
    wait_for(lambda: not any(Path(f"/proc/{pid}").exists() for pid in forked), 10,
             "a child of the stopped helper lives on")
    _replaced(old)
