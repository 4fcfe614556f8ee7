"""Built-in IPC domains blocksworld, grippers and visitall against their benchmark suites.

Our PDDL is written from scratch; these tests hold it to the benchmark's vocabulary (names,
arities, argument types), check that every ground truth loads against it once its ``(:domain)``
is renamed, and that a plan Fast Downward finds on our domain is valid on the benchmark's own.
"""

from __future__ import annotations

import importlib.util
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from app.planning.domain_spec import DomainSpec, load_domain_dir
from app.planning.glossary import template_slots
from app.planning.mapper import to_problem_pddl
from app.planning.pddl import DomainModel, parse_domain, parse_task, rename_problem_domain
from app.planning.validate import validate_texts

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT.parent / "shared" / "bench"
SUITES = {
    "blocksworld": (BENCH / "llmp" / "blocksworld", "blocksworld-4ops"),
    "grippers": (BENCH / "llmp" / "grippers", "gripper-strips"),
    "visitall": (BENCH / "visitall", "grid-visit-all"),
}
PROBLEMS = (*(f"p{i:02d}" for i in range(1, 11)),)
SOLVE_LIMIT_S = 30

pytestmark = pytest.mark.skipif(not BENCH.is_dir(), reason="benchmark data not present")


def _driver() -> Path:
    spec = importlib.util.find_spec("up_fast_downward")
    assert spec is not None and spec.submodule_search_locations is not None
    return Path(next(iter(spec.submodule_search_locations))) / "downward" / "fast-downward.py"


def _solve(domain_text: str, problem_text: str) -> list[str] | None:
    """Run the FD driver with lama-first; return the plan's steps, or None when none was found."""
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "domain.pddl").write_text(domain_text, encoding="utf-8")
        (work / "problem.pddl").write_text(problem_text, encoding="utf-8")
        command = [
            sys.executable, str(_driver()), "--overall-time-limit", f"{SOLVE_LIMIT_S}s",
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


def _ours(domain: str) -> DomainSpec:
    return load_domain_dir(ROOT / "domains" / domain)


def _theirs(domain: str) -> DomainModel:
    return parse_domain((SUITES[domain][0] / "domain.pddl").read_text(encoding="utf-8"))


def _ground_truth(domain: str, problem: str) -> str:
    return (SUITES[domain][0] / f"{problem}.pddl").read_text(encoding="utf-8")


@pytest.mark.parametrize("domain", sorted(SUITES))
def test_domain_loads_with_its_glossary(domain: str) -> None:
    spec = _ours(domain)
    assert spec.id == domain == spec.model.name
    assert SUITES[domain][1] in spec.aliases
    assert spec.planner_config == "lama-first"
    for name, gloss in spec.glossary.predicates.items():
        assert gloss.templates, name
    for name, action in spec.glossary.actions.items():
        arity = spec.model.actions[name].arity
        assert sorted(template_slots(action.template)) == list(range(arity))


@pytest.mark.parametrize("domain", sorted(SUITES))
def test_vocabulary_equals_the_benchmark(domain: str) -> None:
    ours, theirs = _ours(domain).model, _theirs(domain)
    assert {t: ours.ancestors(t) for t in ours.types} == {
        t: theirs.ancestors(t) for t in theirs.types
    }
    assert ours.constants == theirs.constants
    assert {n: p.arg_types for n, p in ours.predicates.items()} == {
        n: p.arg_types for n, p in theirs.predicates.items()
    }
    # Parameter names may differ; their number and types may not.
    assert {n: tuple(t for _, t in a.parameters) for n, a in ours.actions.items()} == {
        n: tuple(t for _, t in a.parameters) for n, a in theirs.actions.items()
    }


@pytest.mark.parametrize("domain", sorted(SUITES))
@pytest.mark.parametrize("problem", (*PROBLEMS, "p_example"))
def test_ground_truth_parses_against_ours(domain: str, problem: str) -> None:
    if not (SUITES[domain][0] / f"{problem}.pddl").is_file():
        pytest.skip(f"the {domain} suite has no {problem}")
    spec = _ours(domain)
    text = rename_problem_domain(_ground_truth(domain, problem), spec.id)
    parsed = parse_task(spec.pddl_text, text)
    assert parsed.problem.domain_name == spec.id
    assert parsed.problem.goal
    assert all(t in spec.model.types for t in parsed.problem.objects.values())
    assert all(a.predicate in spec.model.predicates for a in parsed.problem.init)


@pytest.mark.parametrize("domain", sorted(SUITES))
def test_plan_on_ours_is_valid_on_theirs(domain: str) -> None:
    spec = _ours(domain)
    # The goals of blocksworld's and grippers' p01 already hold; p02 makes the planner work.
    problem = "p02"
    truth = _ground_truth(domain, problem)
    plan = _solve(spec.pddl_text, rename_problem_domain(truth, spec.id))
    assert plan is not None and plan
    theirs = (SUITES[domain][0] / "domain.pddl").read_text(encoding="utf-8")
    verdict = validate_texts(theirs, truth, plan)
    assert verdict.valid, verdict.reason


@pytest.mark.parametrize("domain", sorted(SUITES))
def test_worked_example_solves(domain: str) -> None:
    spec = _ours(domain)
    problem = to_problem_pddl(spec.model, spec.example_extraction, problem_name="example")
    plan = _solve(spec.pddl_text, problem)
    assert plan is not None and plan
    assert validate_texts(spec.pddl_text, problem, plan).valid
