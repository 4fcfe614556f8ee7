"""Built-in IPC domains barman, floortile, storage, termes, tyreworld against the LLM+P benchmark.

Our PDDL is written from scratch; these tests hold it to the benchmark's vocabulary (names,
arities, argument types), check that every ground-truth problem loads against it, and that
plans Fast Downward finds on our domain are valid on the benchmark's own domain.
"""

from __future__ import annotations

import re

import pytest
from support.domains import ROOT, builtin_domain, solve

from app.planning.domains.glossary import template_slots
from app.planning.mapper import to_problem_pddl
from app.planning.model.pddl import DomainModel, parse_domain, parse_task, rename_problem_domain
from app.planning.validate.validator import validate_texts

BENCH = ROOT.parent / "shared" / "bench" / "llmp"
DOMAINS = ("barman", "floortile", "storage", "termes", "tyreworld")
PROBLEMS = tuple(f"p{i:02d}" for i in range(1, 11))

pytestmark = pytest.mark.skipif(not BENCH.is_dir(), reason="benchmark data not present")


def _bench_domain_text(domain: str) -> str:
    # The benchmark's tyreworld uses its tools without declaring them; domain_constants.pddl is
    # the same domain with the declaration.
    name = "domain_constants.pddl" if domain == "tyreworld" else "domain.pddl"
    return (BENCH / domain / name).read_text(encoding="utf-8")


def _ground_truth(domain: str, problem: str) -> str:
    folder = BENCH / domain / "gt_without_constants" if domain == "tyreworld" else BENCH / domain
    return (folder / f"{problem}.pddl").read_text(encoding="utf-8")


def _signature(model: DomainModel) -> tuple[object, ...]:
    return (
        {name: sig.arg_types for name, sig in model.predicates.items()},
        {name: tuple(t for _, t in sig.parameters) for name, sig in model.actions.items()},
        dict(model.types),
        dict(model.constants),
        model.has_action_costs,
    )


@pytest.mark.parametrize("domain", DOMAINS)
def test_loads_and_matches_benchmark_vocabulary(domain: str) -> None:
    spec = builtin_domain(domain)
    bench = parse_domain(_bench_domain_text(domain))
    assert spec.id == spec.model.name == domain
    assert _signature(spec.model) == _signature(bench)
    assert spec.planner_config == "lama-first"
    if bench.name != domain:
        assert bench.name in spec.aliases


@pytest.mark.parametrize("domain", DOMAINS)
def test_every_ground_truth_parses_againstbuiltin_domain(domain: str) -> None:
    spec = builtin_domain(domain)
    for problem in PROBLEMS:
        text = rename_problem_domain(_ground_truth(domain, problem), domain)
        task = parse_task(spec.pddl_text, text)
        assert task.problem.goal, f"{domain} {problem}: empty goal"
        for atom in task.problem.init:
            assert atom.predicate in spec.model.predicates, f"{domain} {problem}: {atom}"


def test_tyreworld_tools_are_constants() -> None:
    spec = builtin_domain("tyreworld")
    assert dict(spec.model.constants) == {"wrench": "tool", "jack": "tool", "pump": "tool"}
    task = parse_task(spec.pddl_text, rename_problem_domain(_ground_truth("tyreworld", "p01"),
                                                            "tyreworld"))
    assert not {"wrench", "jack", "pump"} & set(task.problem.objects)


@pytest.mark.parametrize("domain", DOMAINS)
def test_worked_example_uses_declared_vocabulary(domain: str) -> None:
    spec = builtin_domain(domain)
    model = spec.model
    example = spec.example_extraction
    types = {o.name: o.type for o in example.objects}
    assert all(t in model.types for t in types.values())
    assert not set(types) & set(model.constants)
    types.update(model.constants)
    for fact in (*example.init, *example.goal):
        sig = model.predicates[fact.predicate]
        assert len(fact.args) == sig.arity, fact
        for arg, allowed in zip(fact.args, sig.arg_types, strict=True):
            type_name = types[arg]
            assert type_name is not None and model.is_subtype(type_name, allowed), (fact, arg)


@pytest.mark.parametrize("domain", DOMAINS)
def test_worked_example_solves_to_a_valid_plan(domain: str) -> None:
    spec = builtin_domain(domain)
    problem = to_problem_pddl(spec.model, spec.example_extraction, problem_name="example")
    plan = solve(spec.pddl_text, problem)
    assert plan, f"{domain}: the worked example does not solve"
    assert validate_texts(spec.pddl_text, problem, plan).valid


@pytest.mark.parametrize("domain", DOMAINS)
def test_plan_on_ours_is_valid_on_the_benchmark_domain(domain: str) -> None:
    spec = builtin_domain(domain)
    ground_truth = _ground_truth(domain, "p01")
    plan = solve(spec.pddl_text, rename_problem_domain(ground_truth, domain))
    assert plan, f"{domain} p01 does not solve on our domain"
    bench_text = _bench_domain_text(domain)
    bench_name = parse_domain(bench_text).name
    verdict = validate_texts(bench_text, rename_problem_domain(ground_truth, bench_name), plan)
    assert verdict.valid, verdict.reason
    ours = validate_texts(spec.pddl_text, rename_problem_domain(ground_truth, domain), plan)
    assert ours.valid and ours.cost == verdict.cost


# Sentences copied from the benchmark task texts, with the predicate each one states. The
# templates must read them: this is what the rule-based extractor relies on.
PHRASES = {
    "barman": [
        ("shot1 contains cocktail1", "contains", False),
        ("The first ingredient of cocktail1 is ingredient3", "cocktail-part1", False),
        ("The second ingredient of cocktail1 is ingredient1", "cocktail-part2", False),
    ],
    "floortile": [
        ("robot1 is at tile_0-1", "robot-at", False),
        ("tile_1-1 is white", "painted", False),
        ("Each robot can paint in color white", "available-color", False),
    ],
    "storage": [
        ("crate0 is on container-0-0", "on", False),
        ("hoist0 is in depot48-1-1", "at", False),
        ("depot48-1-1 and loadarea are connected", "connected", False),
    ],
    "termes": [
        ("The robot is at pos-2-0", "at", False),
        ("The depot for new blocks is at pos-2-0", "is-depot", False),
        ("the height at pos-1-2 is 3", "height", False),
        ("You cannot have an unplaced block at the end", "has-block", True),
    ],
    "tyreworld": [
        ("The intact tyres are not inflated", "not-inflated", False),
        ("The nuts are tight on the hubs", "tight", False),
        ("The hubs are fastened", "fastened", False),
        ("The flat tyres are on the hubs", "on", False),
    ],
}


def _template_regex(template: str) -> re.Pattern[str]:
    # A slot takes a name or a noun phrase ("the intact tyres"): the texts use both.
    parts = re.split(r"(\{\d+\})", template)
    body = "".join(r"(.+?)" if template_slots(p) else re.escape(p) for p in parts)
    return re.compile(body, re.IGNORECASE)


@pytest.mark.parametrize("domain", DOMAINS)
def test_templates_read_the_benchmark_phrasings(domain: str) -> None:
    spec = builtin_domain(domain)
    texts = " ".join(
        " ".join(p.read_text(encoding="utf-8").split()).lower()
        for p in (BENCH / domain).glob("p*.nl")
    )
    for sentence, predicate, negated in PHRASES[domain]:
        assert sentence.lower() in texts, f"not a benchmark phrasing: {sentence!r}"
        gloss = spec.glossary.predicates[predicate]
        templates = gloss.negated_templates if negated else gloss.templates
        assert any(_template_regex(t).fullmatch(sentence) for t in templates), sentence
