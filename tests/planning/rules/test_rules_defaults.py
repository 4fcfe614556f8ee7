"""The glossary's generic mechanisms for what a task leaves unsaid (domains/README.md): facts that
hold unless the text says otherwise (``defaults``), chains of numbered objects (``chain``),
numbers read as numbered objects (``numerals``, ``up_to``) and a drawn grid's size (``sized_by``).
A default never contradicts the text, and every fact it adds is reported."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from app.planning.domains.glossary import GlossaryError
from app.planning.domains.spec import DomainSpec, DomainSpecError, load_domain, load_domain_dir
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Extraction, Fact, ObjectDecl
from app.planning.model.pddl import parse_task, rename_problem_domain
from app.planning.rules import RulesResult, extract_with_rules

ROOT = Path(__file__).resolve().parents[3]
BENCH = ROOT.parent / "shared" / "bench" / "llmp"


def _spec(domain: str) -> DomainSpec:
    return load_domain_dir(ROOT / "domains" / domain)


def _warnings(result: RulesResult) -> list[str]:
    return [d.code for d in result.diagnostics if d.severity is not Severity.INFO]


def _reported(result: RulesResult, *codes: str) -> set[str]:
    return {s for d in result.diagnostics if d.code in codes for s in d.subject}


def _truth(spec: DomainSpec, path: Path) -> Extraction:
    text = rename_problem_domain(path.read_text(encoding="utf-8"), spec.id)
    return Extraction.from_problem(parse_task(spec.pddl_text, text).problem)


@pytest.mark.skipif(not BENCH.is_dir(), reason="benchmark data not present")
@pytest.mark.parametrize("domain", ["floortile", "termes"])
def test_shared_tasks_read_exactly_and_every_unsaid_fact_is_reported(domain: str) -> None:
    spec = _spec(domain)
    for nl in sorted((BENCH / domain).glob("p[0-9][0-9].nl")):
        result = extract_with_rules(spec, nl.read_text(encoding="utf-8"))
        truth = _truth(spec, nl.with_suffix(".pddl"))
        got = result.extraction
        assert (set(got.objects), set(got.init), set(got.goal)) == (
            set(truth.objects), set(truth.init), set(truth.goal)), nl.stem
        assert _warnings(result) == [], nl.stem
        # What the defaults and chains added is what the reader has no sentence for.
        bare = extract_with_rules(_without_unsaid(spec), nl.read_text(encoding="utf-8")).extraction
        added = {str(f) for f in (set(got.init) - set(bare.init)) | (set(got.goal) - set(bare.goal))}
        assert added and added == _reported(result, "defaulted_fact", "chained_objects"), nl.stem


def _without_unsaid(spec: DomainSpec) -> DomainSpec:
    """The same domain without its defaults and chains."""
    types = {n: replace(t, chain=()) for n, t in spec.glossary.types.items()}
    return replace(spec, glossary=replace(spec.glossary, types=types, defaults=()))


@pytest.mark.parametrize("domain", ["floortile", "termes"])
def test_worked_example_reads_back(domain: str) -> None:
    spec = _spec(domain)
    result = extract_with_rules(spec, spec.example_task)
    got, want = result.extraction, spec.example_extraction
    assert (set(got.objects), set(got.init), set(got.goal)) == (
        set(want.objects), set(want.init), set(want.goal))
    assert _warnings(result) == []


FLOOR = """You have 2 rows and 2 columns of unpainted floor tiles.
tile_0-1 tile_0-2
tile_1-1 tile_1-2
You have 2 robots.
Each robot can paint in color white or black.
robot1 is at tile_0-1.
robot2 is at tile_1-2.
"""


def test_a_default_yields_to_what_the_text_says() -> None:
    spec = _spec("floortile")
    text = FLOOR + ("tile_1-1 is painted black. robot1 has black paint.\n"
                    "Your goal is to paint the grid: tile_0-2 is white.")
    result = extract_with_rules(spec, text)
    init = set(result.extraction.init)
    # Occupied or painted tiles are not clear; robot1's stated colour is kept, robot2's default.
    assert {f.args[0] for f in init if f.predicate == "clear"} == {"tile_0-2"}
    assert {f for f in init if f.predicate == "robot-has"} == {
        Fact("robot-has", ("robot1", "black")), Fact("robot-has", ("robot2", "black"))}
    assert _reported(result, "defaulted_fact") == {"(clear tile_0-2)", "(robot-has robot2 black)"}


def test_a_default_names_no_object_the_text_lacks() -> None:
    spec = _spec("floortile")
    text = FLOOR.replace("You have 2 robots.", "You have 1 robot.").replace(
        "robot2 is at tile_1-2.\n", "") + "Your goal is to paint the grid: tile_1-1 is white."
    result = extract_with_rules(spec, text)
    assert "robot2" not in {o.name for o in result.extraction.objects}
    assert {f for f in result.extraction.init if f.predicate == "robot-has"} == {
        Fact("robot-has", ("robot1", "white"))}


def test_a_stated_negation_cancels_a_default() -> None:
    text = FLOOR + "tile_1-1 is not clear. Your goal is to paint the grid: tile_0-2 is white."
    init = set(extract_with_rules(_spec("floortile"), text).extraction.init)
    assert Fact("clear", ("tile_1-1",)) not in init and Fact("clear", ("tile_0-2",)) in init


def test_known_facts_cancel_defaults_and_are_not_repeated() -> None:
    spec = _spec("floortile")
    text = "Your goal is to paint the tiles. tile_0-1 should be painted white. tile_0-2 should be black."
    known = Extraction(
        objects=(ObjectDecl("robot1", "robot"), ObjectDecl("tile_0-1", "tile"),
                 ObjectDecl("tile_0-2", "tile")),
        init=(Fact("robot-at", ("robot1", "tile_0-1")), Fact("clear", ("tile_0-2",))),
    )
    alone = set(extract_with_rules(spec, text).extraction.init)
    assert alone == {Fact("clear", ("tile_0-1",)), Fact("clear", ("tile_0-2",))}
    assert extract_with_rules(spec, text, known=known).extraction.init == ()


TERMES = """The robot is on a grid with 2 rows and 2 columns.
pos-0-0 pos-0-1
pos-1-0 pos-1-1
The robot is at pos-0-0.
The depot for new blocks is at pos-0-0.
The maximum height of blocks is three.
"""


def test_numbers_name_numbered_objects_and_their_chain() -> None:
    spec = _spec("termes")
    text = TERMES + ("The height at pos-1-1 is 1.\n"
                     "Your goal is to build blocks so that the height at pos-0-1 is 3, "
                     "the height at pos-1-1 is 2.")
    result = extract_with_rules(spec, text)
    e = result.extraction
    assert {o.name for o in e.objects if o.type == "numb"} == {"n0", "n1", "n2", "n3"}
    assert {f for f in e.init if f.predicate == "succ"} == {
        Fact("succ", ("n1", "n0")), Fact("succ", ("n2", "n1")), Fact("succ", ("n3", "n2"))}
    heights = {f.args for f in e.init if f.predicate == "height"}
    assert heights == {("pos-0-0", "n0"), ("pos-0-1", "n0"), ("pos-1-0", "n0"), ("pos-1-1", "n1")}
    assert set(e.goal) == {Fact("height", ("pos-0-1", "n3")), Fact("height", ("pos-1-1", "n2")),
                           Fact("height", ("pos-0-0", "n0")), Fact("height", ("pos-1-0", "n0"))}
    assert _warnings(result) == []


def test_a_text_that_states_the_chain_keeps_its_own() -> None:
    text = TERMES + ("n1 is one block higher than n0. n3 is one block higher than n1.\n"
                     "Your goal is to build blocks so that the height at pos-0-1 is 3.")
    result = extract_with_rules(_spec("termes"), text)
    assert {f.args for f in result.extraction.init if f.predicate == "succ"} == {
        ("n1", "n0"), ("n3", "n1")}
    assert "chain_stated" in [d.code for d in result.diagnostics]


def test_a_grid_size_the_drawing_lacks_is_reported() -> None:
    text = TERMES.replace("2 rows", "3 rows") + "Your goal is that the height at pos-0-1 is 1."
    result = extract_with_rules(_spec("termes"), text)
    assert "layout_size_mismatch" in _warnings(result)


def test_barman_levels_chain_and_the_shaker_starts_empty() -> None:
    text = ("You have 1 shaker with 3 levels, 1 shot glass: shot1. "
            "The shaker and shot glasses are clean, empty, and on the table. ")
    init = set(extract_with_rules(_spec("barman"), text).extraction.init)
    assert {Fact("next", ("l0", "l1")), Fact("next", ("l1", "l2")),
            Fact("shaker-empty-level", ("shaker1", "l0")), Fact("shaker-level", ("shaker1", "l0"))} <= init
    full = text + "shaker1 contains cocktail1. shaker1 is at level l1."
    init = set(extract_with_rules(_spec("barman"), full).extraction.init)
    assert Fact("shaker-level", ("shaker1", "l0")) not in init
    assert Fact("shaker-level", ("shaker1", "l1")) in init


# --- a new domain gets all of it by writing yaml ------------------------------------------------

STEPS_PDDL = """
(define (domain steps)
  (:requirements :strips :typing)
  (:types step lamp)
  (:predicates (above ?a - step ?b - step) (unlit ?l - lamp) (lit ?l - lamp) (on-step ?l - lamp ?s - step))
  (:action switch :parameters (?l - lamp) :precondition (unlit ?l) :effect (and (lit ?l) (not (unlit ?l)))))
"""
STEPS_YAML = """
id: steps
title: Steps
description: Lamps stand on numbered steps.
types:
  step: {meaning: a step, nouns: [step, steps], numerals: "s{}", up_to: "the stair has {} steps",
         chain: "{1} is above {0}"}
  lamp: {meaning: a lamp, nouns: [lamp, lamps]}
predicates:
  above: {meaning: "{0} is above {1}", templates: ["{0} is above {1}"]}
  unlit: {meaning: "{0} is off", templates: ["{0} is off"]}
  lit: {meaning: "{0} is lit", templates: ["{0} is lit"]}
  on-step: {meaning: "{0} stands on {1}", templates: ["{0} stands on step {1}"]}
actions:
  switch: {meaning: switch a lamp on, template: "switch on {0}"}
defaults:
  init: [{states: "every lamp is off", unless: [lit]}]
example:
  task: "The stair has 1 steps. lamp1 stands on step 1. Your goal is that lamp1 is lit."
  extraction:
    objects: [{name: s0, type: step}, {name: s1, type: step}, {name: lamp1, type: lamp}]
    init: [{predicate: above, args: [s1, s0]}, {predicate: on-step, args: [lamp1, s1]},
           {predicate: unlit, args: [lamp1]}]
    goal: [{predicate: lit, args: [lamp1]}]
"""


def test_a_new_domain_gets_defaults_chains_and_numerals_from_its_yaml() -> None:
    spec = load_domain(STEPS_PDDL, STEPS_YAML)
    text = "The stair has 2 steps. lamp1 stands on step 2. lamp2 is lit. Your goal is that lamp1 is lit."
    e = extract_with_rules(spec, text).extraction
    assert set(e.init) == {Fact("above", ("s1", "s0")), Fact("above", ("s2", "s1")),
                           Fact("on-step", ("lamp1", "s2")), Fact("lit", ("lamp2",)),
                           Fact("unlit", ("lamp1",))}
    example = extract_with_rules(spec, spec.example_task).extraction
    assert set(example.init) == set(spec.example_extraction.init)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("up_to: \"the stair has {} steps\",", "up_to: \"the stair has steps\","), "largest number"),
        (("numerals: \"s{}\", up_to", "up_to"), "needs 'numerals'"),
        (("chain: \"{1} is above {0}\"", "chain: \"{1} is above\""), "once each"),
        (("unless: [lit]", "unless: [bright]"), "does not declare"),
        (("  init: [{states:", "  start: [{states:"), "only 'init' and 'goal'"),
        (("unless: [lit]}", "unless: [lit], when: x}"), "'states' and 'unless'"),
    ],
)
def test_malformed_new_keys_are_refused(change: tuple[str, str], message: str) -> None:
    assert change[0] in STEPS_YAML
    with pytest.raises((GlossaryError, DomainSpecError), match=message):
        load_domain(STEPS_PDDL, STEPS_YAML.replace(*change))
