"""The rule extractor on tasks of our own (tests/planning/rules/reader_tasks/*.yaml), plainly and freely
worded: each is read whole with the true facts, or says what it could not read; never a false fact."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import yaml

from app.planning.domains.spec import load_domain_dir
from app.planning.model.diagnostics import Severity
from app.planning.rules import extract_with_rules

TASKS = Path(__file__).parent / "reader_tasks"
DOMAINS = Path(__file__).resolve().parents[3] / "domains"


@dataclass(frozen=True)
class Task:
    domain: str
    id: str
    text: str
    objects: frozenset[str]
    init: frozenset[str]
    goal: frozenset[str]
    solved: bool
    """Whether the extractor reads it whole today: a solved task must stay solved."""


def _tasks() -> list[Task]:
    found: list[Task] = []
    for path in sorted(TASKS.glob("*.yaml")):
        data: Any = yaml.safe_load(path.read_text(encoding="utf-8"))
        for t in data["tasks"]:
            found.append(Task(data["domain"], t["id"], t["text"], frozenset(t["objects"]),
                              frozenset(t["init"]), frozenset(t["goal"]), bool(t.get("solved"))))
    return found


ALL = _tasks()


def _read(task: Task) -> tuple[frozenset[str], frozenset[str], frozenset[str], list[str]]:
    result = extract_with_rules(load_domain_dir(DOMAINS / task.domain), task.text)
    e = result.extraction
    reported = [d.message for d in result.diagnostics if d.severity in (Severity.WARNING, Severity.ERROR)]
    return (frozenset(f"{o.name} - {o.type}" for o in e.objects), frozenset(str(f) for f in e.init),
            frozenset(str(f) for f in e.goal), reported)


@pytest.mark.parametrize("task", ALL, ids=[f"{t.domain}-{t.id}" for t in ALL])
def test_reads_true_facts_or_says_what_it_did_not_read(task: Task) -> None:
    objects, init, goal, reported = _read(task)
    assert init <= task.init, f"false initial facts: {sorted(init - task.init)}"
    assert goal <= task.goal, f"false goal facts: {sorted(goal - task.goal)}"
    whole = objects == task.objects and init == task.init and goal == task.goal
    # A wrong success: an incomplete reading that says nothing is missing.
    assert whole or reported, (
        f"incomplete without a warning: missing {sorted(task.init - init)} {sorted(task.goal - goal)}"
        f" objects {sorted(task.objects ^ objects)}"
    )
    if task.solved:
        assert whole, f"no longer read whole: {reported}"
