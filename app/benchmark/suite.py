"""A benchmark suite folder: ``domain.pddl`` and pairs ``pNN.nl`` + ``pNN.pddl``.

Optional per task: ``pNN.observation.json`` (passed as the observation) and ``pNN.meta.json``
(``gt_cost``: the optimal plan length). Suite-level conventions: where a suite ships
``domain_constants.pddl`` (a domain that declares constants the plain one uses undeclared) it is
the reference domain, and ``gt_without_constants/pNN.pddl`` replaces the ground truths.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from app.planning import PlanningError

TASK_FILE = re.compile(r"^(p\d+)\.nl$")


class SuiteError(PlanningError):
    """A folder is not a benchmark suite."""

    code = "invalid_suite"


@dataclass(frozen=True)
class SuiteTask:
    id: str
    text: str
    ground_truth: str
    observation: Any = None
    gt_cost: int | None = None


@dataclass(frozen=True)
class Suite:
    name: str
    path: Path
    domain_text: str
    tasks: tuple[SuiteTask, ...]


def load_suite(path: Path) -> Suite:
    """Read a suite folder. Raises ``SuiteError`` when it has no domain or no tasks."""
    if not path.is_dir():
        raise SuiteError(f"{path} is not a folder")
    domain = path / "domain_constants.pddl"
    if not domain.is_file():
        domain = path / "domain.pddl"
    if not domain.is_file():
        raise SuiteError(f"{path} has no domain.pddl")
    gt_dir = path / "gt_without_constants"
    if not gt_dir.is_dir():
        gt_dir = path
    tasks: list[SuiteTask] = []
    for nl in sorted(path.iterdir()):
        match = TASK_FILE.match(nl.name)
        if not match:
            continue
        task_id = match.group(1)
        gt = gt_dir / f"{task_id}.pddl"
        if not gt.is_file():
            continue
        observation = None
        obs_file = path / f"{task_id}.observation.json"
        if obs_file.is_file():
            observation = json.loads(obs_file.read_text(encoding="utf-8"))
        gt_cost = None
        meta_file = path / f"{task_id}.meta.json"
        if meta_file.is_file():
            meta = json.loads(meta_file.read_text(encoding="utf-8"))
            cost = meta.get("gt_cost") if isinstance(meta, dict) else None
            gt_cost = int(cost) if isinstance(cost, int | float) else None
        tasks.append(
            SuiteTask(task_id, nl.read_text(encoding="utf-8"), gt.read_text(encoding="utf-8"),
                      observation, gt_cost)
        )
    if not tasks:
        raise SuiteError(f"{path} has no pNN.nl + pNN.pddl task pairs")
    return Suite(path.name, path, domain.read_text(encoding="utf-8"), tuple(tasks))
