"""Running ``duplex bench`` in-process on a small suite (the bench's cost and quality tests)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from app.cli import main
from app.planning.downward.solve import SolverLimits, solve
from app.planning.model.pddl import parse_domain, rename_problem_domain


def copy_suite(source: Path, folder: Path, tasks: tuple[str, ...], *,
               extras: tuple[str, ...] = ()) -> Path:
    """A suite of ``tasks`` from ``source`` (their text, ground truth and ``extras``)."""
    folder.mkdir()
    (folder / "domain.pddl").write_text((source / "domain.pddl").read_text())
    for task in tasks:
        for ext in ("nl", "pddl", *extras):
            (folder / f"{task}.{ext}").write_text((source / f"{task}.{ext}").read_text())
    return folder


def bench_json(capsys: pytest.CaptureFixture[str], *argv: str) -> Any:
    code = main(["bench", *argv, "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return json.loads(captured.out)


def optimal_cost(suite: Path, task: str) -> int:
    """The task's optimal cost, proven by A* with LM-cut on its ground truth."""
    domain = (suite / "domain.pddl").read_text()
    problem = rename_problem_domain((suite / f"{task}.pddl").read_text(),
                                    parse_domain(domain).name)
    result = solve(domain, problem, config="seq-opt-lmcut", limits=SolverLimits(time_limit_s=30))
    assert result.plan is not None and result.cost is not None, result.message
    return result.cost
