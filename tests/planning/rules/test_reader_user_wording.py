"""The offline reader on tasks of IPC domains worded as other people word them
(tests/planning/rules/user_wording/*.yaml, issue 26 item 4): each domain's glossary is drafted from the
bench's PDDL with some templates reworded by hand, each task is the truth of that bench problem.
A task is read to exactly its problem, or says what it could not read; never a false fact."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import yaml

from app.planning.domains.spec import DomainSpec, load_domain
from app.planning.domains.yaml_text import load_yaml
from app.planning.draft import draft_yaml
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import parse_task
from app.planning.rules import extract_with_rules

TASKS = Path(__file__).parent / "user_wording"
IPC = Path(__file__).resolve().parents[4] / "shared" / "bench" / "ipc-classical"
pytestmark = pytest.mark.skipif(not IPC.is_dir(), reason="../shared/bench/ipc-classical is absent")


@dataclass(frozen=True)
class Task:
    suite: str
    problem: str
    text: str
    solved: bool
    """Whether the reader reads it to exactly its problem today: a solved task must stay so."""


def _tasks() -> list[Task]:
    found: list[Task] = []
    for path in sorted(TASKS.glob("*.yaml")):
        data: Any = yaml.safe_load(path.read_text(encoding="utf-8"))
        found.extend(Task(data["suite"], t["problem"], t["text"], bool(t["solved"]))
                     for t in data["tasks"])
    return found


ALL = _tasks()
_SPECS: dict[str, DomainSpec] = {}


def _spec(suite: str) -> DomainSpec:
    """The suite's drafted glossary, with the fixture's templates (and type nouns) in place of
    the drafted ones."""
    if suite not in _SPECS:
        fixture: Any = yaml.safe_load((TASKS / f"{suite}.yaml").read_text(encoding="utf-8"))
        pddl = (IPC / suite / "domain.pddl").read_text(encoding="utf-8")
        data = load_yaml(draft_yaml(pddl))
        assert isinstance(data, dict)
        for name, wordings in fixture["templates"].items():
            data["predicates"][name] = {"meaning": wordings[0], "templates": wordings}
        for name, nouns in fixture.get("nouns", {}).items():
            data["types"][name]["nouns"] = nouns
        _SPECS[suite] = load_domain(pddl, yaml.safe_dump(data, sort_keys=False))
    return _SPECS[suite]


def _truth(task: Task) -> Extraction:
    pddl = (IPC / task.suite / "domain.pddl").read_text(encoding="utf-8")
    problem = (IPC / task.suite / f"{task.problem}.pddl").read_text(encoding="utf-8")
    return Extraction.from_problem(parse_task(pddl, problem).problem)


def _said(e: Extraction) -> tuple[set[str], set[str], set[str]]:
    return ({f"{o.name} - {o.type}" for o in e.objects}, {str(f) for f in e.init},
            {str(f) for f in e.goal})


@pytest.mark.parametrize("task", ALL, ids=[f"{t.suite}-{t.problem}" for t in ALL])
def test_reads_the_problem_or_says_what_it_did_not_read(task: Task) -> None:
    result = extract_with_rules(_spec(task.suite), task.text)
    objects, init, goal = _said(result.extraction)
    true_objects, true_init, true_goal = _said(_truth(task))
    assert init <= true_init, f"false initial facts: {sorted(init - true_init)}"
    assert goal <= true_goal, f"false goal facts: {sorted(goal - true_goal)}"
    whole = (objects, init, goal) == (true_objects, true_init, true_goal)
    reported = [d.message for d in result.diagnostics if d.severity is not Severity.INFO]
    # A wrong success: an incomplete reading that says nothing is missing.
    assert whole or reported, (
        f"incomplete without a warning: missing {sorted(true_init - init)} "
        f"{sorted(true_goal - goal)} objects {sorted(true_objects ^ objects)}")
    if task.solved:
        assert whole, f"not read whole: {reported}; objects {sorted(true_objects ^ objects)}"
