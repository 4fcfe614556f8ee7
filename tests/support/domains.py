"""Shared pieces of the built-in domain tests (test_builtin_domains.py; no tests here): our domain
folders, and Fast Downward run as a real process on a domain and problem text."""

from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

from app.planning.domains.spec import DomainSpec, load_domain_dir

ROOT = Path(__file__).resolve().parents[2]
SOLVE_LIMIT_S = 30
"""Per-solve budget. floortile p01 takes about 3 s with lama-first; the others solved here
well under 1 s."""


def fd_driver() -> Path:
    spec = importlib.util.find_spec("up_fast_downward")
    assert spec is not None and spec.submodule_search_locations is not None
    return Path(next(iter(spec.submodule_search_locations))) / "downward" / "fast-downward.py"


def solve(domain_text: str, problem_text: str) -> list[str] | None:
    """Run the FD driver with lama-first; return the plan's steps, or None when none was found."""
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "domain.pddl").write_text(domain_text, encoding="utf-8")
        (work / "problem.pddl").write_text(problem_text, encoding="utf-8")
        command = [
            sys.executable, str(fd_driver()), "--overall-time-limit", f"{SOLVE_LIMIT_S}s",
            "--alias", "lama-first", "--plan-file", "plan", "domain.pddl", "problem.pddl",
        ]
        # Own process group: on timeout the search process must die with the driver.
        proc = subprocess.Popen(
            command, cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            proc.wait(timeout=SOLVE_LIMIT_S + 15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            return None
        plans = sorted(work.glob("plan*"))
        if proc.returncode != 0 or not plans:
            return None
        text = plans[-1].read_text(encoding="utf-8")
        return [line.strip() for line in text.splitlines() if line.startswith("(")]


def builtin_domain(domain: str) -> DomainSpec:
    """The built-in domain as the service loads it from domains/."""
    return load_domain_dir(ROOT / "domains" / domain)
