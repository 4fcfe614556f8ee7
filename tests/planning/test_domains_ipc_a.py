"""Built-in IPC domains blocksworld, grippers and visitall against their benchmark suites.

Our PDDL is written from scratch; these tests hold it to the benchmark's vocabulary (names,
arities, argument types), check that every ground truth loads against it once its ``(:domain)``
is renamed, and that a plan Fast Downward finds on our domain is valid on the benchmark's own.
"""

from __future__ import annotations

import pytest
from support.domains import ROOT, builtin_domain, solve

from app.planning.domains.glossary import template_slots
from app.planning.mapper import to_problem_pddl
from app.planning.model.pddl import DomainModel, parse_domain, parse_task, rename_problem_domain
from app.planning.validate.validator import validate_texts

BENCH = ROOT.parent / "shared" / "bench"
SUITES = {
    "blocksworld": (BENCH / "llmp" / "blocksworld", "blocksworld-4ops"),
    "grippers": (BENCH / "llmp" / "grippers", "gripper-strips"),
    "visitall": (BENCH / "visitall", "grid-visit-all"),
}
PROBLEMS = (*(f"p{i:02d}" for i in range(1, 11)),)

pytestmark = pytest.mark.skipif(not BENCH.is_dir(), reason="benchmark data not present")


def _theirs(domain: str) -> DomainModel:
    return parse_domain((SUITES[domain][0] / "domain.pddl").read_text(encoding="utf-8"))


def _ground_truth(domain: str, problem: str) -> str:
    return (SUITES[domain][0] / f"{problem}.pddl").read_text(encoding="utf-8")


@pytest.mark.parametrize("domain", sorted(SUITES))
def test_domain_loads_with_its_glossary(domain: str) -> None:
    spec = builtin_domain(domain)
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
    ours, theirs = builtin_domain(domain).model, _theirs(domain)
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
def test_ground_truth_parses_againstbuiltin_domain(domain: str, problem: str) -> None:
    if not (SUITES[domain][0] / f"{problem}.pddl").is_file():
        pytest.skip(f"the {domain} suite has no {problem}")
    spec = builtin_domain(domain)
    text = rename_problem_domain(_ground_truth(domain, problem), spec.id)
    parsed = parse_task(spec.pddl_text, text)
    assert parsed.problem.domain_name == spec.id
    assert parsed.problem.goal
    assert all(t in spec.model.types for t in parsed.problem.objects.values())
    assert all(a.predicate in spec.model.predicates for a in parsed.problem.init)


@pytest.mark.parametrize("domain", sorted(SUITES))
def test_plan_on_ours_is_valid_on_theirs(domain: str) -> None:
    spec = builtin_domain(domain)
    # The goals of blocksworld's and grippers' p01 already hold; p02 makes the planner work.
    problem = "p02"
    truth = _ground_truth(domain, problem)
    plan = solve(spec.pddl_text, rename_problem_domain(truth, spec.id))
    assert plan is not None and plan
    theirs = (SUITES[domain][0] / "domain.pddl").read_text(encoding="utf-8")
    verdict = validate_texts(theirs, truth, plan)
    assert verdict.valid, verdict.reason


@pytest.mark.parametrize("domain", sorted(SUITES))
def test_worked_example_solves(domain: str) -> None:
    spec = builtin_domain(domain)
    problem = to_problem_pddl(spec.model, spec.example_extraction, problem_name="example")
    plan = solve(spec.pddl_text, problem)
    assert plan is not None and plan
    assert validate_texts(spec.pddl_text, problem, plan).valid
