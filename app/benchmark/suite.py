"""A benchmark suite folder: ``domain.pddl`` and pairs ``pNN.nl`` + ``pNN.pddl``.

A folder of problems without texts (only ``pNN.pddl``, as the IPC ships them) is a suite too:
each task's text is then said from its ground truth in the domain's templates
(``with_said_texts``), which measures the round trip of the domain's glossary. A folder whose
problems each bring their own domain (``pNN-domain.pddl``) is one suite per problem
(``load_suites``).

Optional per task: ``pNN.observation.json`` (passed as the observation) and ``pNN.meta.json``
(``gt_cost``: the optimal plan length). Suite-level conventions: where a suite ships
``domain_constants.pddl`` (a domain that declares constants the plain one uses undeclared) it is
the reference domain, and ``gt_without_constants/pNN.pddl`` replaces the ground truths.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from app.planning import DomainSpec, Extraction, PlanningError
from app.planning.draft import say_task
from app.planning.model import parse_task

TASK_FILE = re.compile(r"^(p\d+)\.nl$")
PROBLEM_FILE = re.compile(r"^(p\d+)\.pddl$")
OWN_DOMAIN_FILE = re.compile(r"^(p\d+)-domain\.pddl$")


class SuiteError(PlanningError):
    """A folder is not a benchmark suite."""

    code = "invalid_suite"


@dataclass(frozen=True)
class SuiteTask:
    id: str
    text: str
    """The task in words; "" in a suite of problems without texts until they are said."""
    ground_truth: str
    observation: Any = None
    gt_cost: int | None = None


@dataclass(frozen=True)
class Suite:
    name: str
    path: Path
    domain_text: str
    tasks: tuple[SuiteTask, ...]
    texts_said: bool = False
    """The folder has no texts: each task's is said from its ground truth (``with_said_texts``)."""


def load_suites(path: Path) -> tuple[Suite, ...]:
    """The suites of a folder: itself, or where each problem brings its own domain
    (``pNN-domain.pddl`` beside ``pNN.pddl``) and there is no ``domain.pddl``, one suite a
    problem, named ``FOLDER-pNN``. Raises ``SuiteError`` as ``load_suite`` does."""
    if path.is_dir() and not (path / "domain.pddl").is_file():
        own = sorted(m.group(1) for f in path.iterdir() if (m := OWN_DOMAIN_FILE.match(f.name)))
        if own:
            return tuple(_load(path, f"{path.name}-{task_id}", path / f"{task_id}-domain.pddl",
                               only=task_id) for task_id in own)
    return (load_suite(path),)


def load_suite(path: Path) -> Suite:
    """Read a suite folder. Raises ``SuiteError`` when it has no domain or no tasks."""
    if not path.is_dir():
        raise SuiteError(f"{path} is not a folder")
    domain = path / "domain_constants.pddl"
    if not domain.is_file():
        domain = path / "domain.pddl"
    if not domain.is_file():
        raise SuiteError(f"{path} has no domain.pddl (nor pNN-domain.pddl files, one a problem)")
    return _load(path, path.name, domain)


def _load(path: Path, name: str, domain: Path, *, only: str | None = None) -> Suite:
    """The suite of ``path``'s tasks (``only``: just that one) on the ``domain`` file."""
    gt_dir = path / "gt_without_constants"
    if not gt_dir.is_dir():
        gt_dir = path
    texts = {m.group(1): f for f in sorted(path.iterdir()) if (m := TASK_FILE.match(f.name))}
    said = not texts
    if said:  # problems without texts: every pNN.pddl is a task
        texts = {m.group(1): f for f in sorted(gt_dir.iterdir())
                 if (m := PROBLEM_FILE.match(f.name))}
    if only is not None:
        texts = {task_id: f for task_id, f in texts.items() if task_id == only}
    tasks: list[SuiteTask] = []
    for task_id, nl in texts.items():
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
        text = "" if said else nl.read_text(encoding="utf-8")
        tasks.append(SuiteTask(task_id, text, gt.read_text(encoding="utf-8"), observation,
                               gt_cost))
    if not tasks:
        raise SuiteError(f"{path} has no pNN.nl + pNN.pddl task pairs and no pNN.pddl problems")
    return Suite(name, path, domain.read_text(encoding="utf-8"), tuple(tasks), said)


def with_said_texts(suite: Suite, spec: DomainSpec) -> tuple[Suite, tuple[str, ...]]:
    """A suite of problems without texts with each task said from its ground truth in
    ``spec``'s templates (``app.planning.draft.say_task``), and a note for each task left out
    because it cannot be said (a goal that is no conjunction of facts, say). A suite with texts
    is returned as it is."""
    if not suite.texts_said:
        return suite, ()
    tasks: list[SuiteTask] = []
    left_out: list[str] = []
    for task in suite.tasks:
        try:
            problem = parse_task(spec.pddl_text, task.ground_truth).problem
            text = say_task(spec, Extraction.from_problem(problem))
        except PlanningError as exc:
            left_out.append(f"{task.id}: its ground truth cannot be said ({exc})")
            continue
        tasks.append(replace(task, text=text))
    if not tasks:
        raise SuiteError(f"{suite.path}: no task's ground truth can be said in the domain's "
                         f"templates ({left_out[0]})")
    return replace(suite, tasks=tuple(tasks)), tuple(left_out)
