"""The built-in IPC domains against their benchmark suites.

Our PDDL is written from scratch; these tests hold it to the benchmark's vocabulary (names,
arities, argument types), check that every ground truth loads against it once its ``(:domain)``
is renamed, that the worked example solves, and that a plan Fast Downward finds on our domain
is valid, at the same cost, on the benchmark's own.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pytest
from support.domains import ROOT, builtin_domain, solve

from app.planning.domains.glossary import template_slots
from app.planning.mapper import to_problem_pddl
from app.planning.model.pddl import DomainModel, parse_domain, parse_task, rename_problem_domain
from app.planning.validate.validator import validate_texts

BENCH = ROOT.parent / "shared" / "bench"


@dataclass(frozen=True)
class Suite:
    folder: Path
    domain_file: str = "domain.pddl"
    """The benchmark's domain; tyreworld's domain.pddl uses its tools without declaring them,
    and domain_constants.pddl is the same domain with the declaration."""
    ground_truths: str = "."
    """Where the ground truths are, in the folder (tyreworld's go with domain_constants.pddl)."""
    plan_problem: str = "p01"
    """The problem a plan is found for; blocksworld's and grippers' p01 goals already hold."""
    example_problem: bool = False
    """Whether the suite's p_example is checked too (visitall has none; floortile's names an
    object it never declares, robot2)."""

    def domain_text(self) -> str:
        return (self.folder / self.domain_file).read_text(encoding="utf-8")

    def ground_truth(self, problem: str) -> Path:
        return self.folder / self.ground_truths / f"{problem}.pddl"


SUITES = {
    "blocksworld": Suite(BENCH / "llmp" / "blocksworld", plan_problem="p02",
                         example_problem=True),
    "grippers": Suite(BENCH / "llmp" / "grippers", plan_problem="p02", example_problem=True),
    "visitall": Suite(BENCH / "visitall"),
    "barman": Suite(BENCH / "llmp" / "barman"),
    "floortile": Suite(BENCH / "llmp" / "floortile"),
    "storage": Suite(BENCH / "llmp" / "storage"),
    "termes": Suite(BENCH / "llmp" / "termes"),
    "tyreworld": Suite(BENCH / "llmp" / "tyreworld", "domain_constants.pddl",
                       "gt_without_constants"),
}
DOMAINS = sorted(SUITES)
GROUND_TRUTHS = [(domain, problem) for domain in DOMAINS
                 for problem in (*(f"p{i:02d}" for i in range(1, 11)),
                                 *(("p_example",) if SUITES[domain].example_problem else ()))]

pytestmark = pytest.mark.skipif(not BENCH.is_dir(), reason="benchmark data not present")


def _vocabulary(model: DomainModel) -> tuple[object, ...]:
    # Parameter names may differ; their number and types may not.
    return (
        {t: model.ancestors(t) for t in model.types},
        dict(model.constants),
        {name: sig.arg_types for name, sig in model.predicates.items()},
        {name: tuple(t for _, t in sig.parameters) for name, sig in model.actions.items()},
        model.has_action_costs,
    )


@pytest.mark.parametrize("domain", DOMAINS)
def test_loads_with_its_glossary_and_the_benchmarks_vocabulary(domain: str) -> None:
    spec = builtin_domain(domain)
    theirs = parse_domain(SUITES[domain].domain_text())
    assert spec.id == spec.model.name == domain
    assert _vocabulary(spec.model) == _vocabulary(theirs)
    assert spec.planner_config == "lama-first"
    if theirs.name != domain:
        assert theirs.name in spec.aliases
    for name, gloss in spec.glossary.predicates.items():
        assert gloss.templates, name
    for name, action in spec.glossary.actions.items():
        assert sorted(template_slots(action.template)) == list(range(spec.model.actions[name].arity))


@pytest.mark.parametrize(("domain", "problem"), GROUND_TRUTHS)
def test_ground_truth_parses_against_the_built_in_domain(domain: str, problem: str) -> None:
    path = SUITES[domain].ground_truth(problem)
    if not path.is_file():
        pytest.skip(f"the {domain} suite has no {problem}")
    spec = builtin_domain(domain)
    parsed = parse_task(spec.pddl_text, rename_problem_domain(path.read_text(encoding="utf-8"),
                                                              spec.id))
    assert parsed.problem.domain_name == spec.id
    assert parsed.problem.goal
    assert all(t in spec.model.types for t in parsed.problem.objects.values())
    assert all(a.predicate in spec.model.predicates for a in parsed.problem.init)


def test_tyreworld_tools_are_constants() -> None:
    spec = builtin_domain("tyreworld")
    assert dict(spec.model.constants) == {"wrench": "tool", "jack": "tool", "pump": "tool"}
    truth = SUITES["tyreworld"].ground_truth("p01").read_text(encoding="utf-8")
    task = parse_task(spec.pddl_text, rename_problem_domain(truth, "tyreworld"))
    assert not {"wrench", "jack", "pump"} & set(task.problem.objects)


@pytest.mark.parametrize("domain", DOMAINS)
def test_worked_example_uses_declared_vocabulary_and_solves(domain: str) -> None:
    spec = builtin_domain(domain)
    model, example = spec.model, spec.example_extraction
    types = {o.name: o.type for o in example.objects}
    assert all(t in model.types for t in types.values() if t is not None)
    assert not set(types) & set(model.constants)
    types.update(model.constants)
    for fact in (*example.init, *example.goal):
        sig = model.predicates[fact.predicate]
        assert len(fact.args) == sig.arity, fact
        for arg, allowed in zip(fact.args, sig.arg_types, strict=True):
            type_name = types[arg] or "object"
            assert model.is_subtype(type_name, allowed), (fact, arg)
    problem = to_problem_pddl(model, example, problem_name="example")
    plan = solve(spec.pddl_text, problem)
    assert plan, f"{domain}: the worked example does not solve"
    assert validate_texts(spec.pddl_text, problem, plan).valid


@pytest.mark.parametrize("domain", DOMAINS)
def test_plan_on_ours_is_valid_on_the_benchmark_domain_at_the_same_cost(domain: str) -> None:
    spec, suite = builtin_domain(domain), SUITES[domain]
    truth = suite.ground_truth(suite.plan_problem).read_text(encoding="utf-8")
    plan = solve(spec.pddl_text, rename_problem_domain(truth, domain))
    assert plan, f"{domain} {suite.plan_problem} does not solve on our domain"
    theirs = suite.domain_text()
    verdict = validate_texts(theirs, rename_problem_domain(truth, parse_domain(theirs).name), plan)
    assert verdict.valid, verdict.reason
    ours = validate_texts(spec.pddl_text, rename_problem_domain(truth, domain), plan)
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


@pytest.mark.parametrize("domain", sorted(PHRASES))
def test_templates_read_the_benchmark_phrasings(domain: str) -> None:
    spec = builtin_domain(domain)
    texts = " ".join(" ".join(p.read_text(encoding="utf-8").split()).lower()
                     for p in SUITES[domain].folder.glob("p*.nl"))
    for sentence, predicate, negated in PHRASES[domain]:
        assert sentence.lower() in texts, f"not a benchmark phrasing: {sentence!r}"
        gloss = spec.glossary.predicates[predicate]
        templates = gloss.negated_templates if negated else gloss.templates
        assert any(_template_regex(t).fullmatch(sentence) for t in templates), sentence
