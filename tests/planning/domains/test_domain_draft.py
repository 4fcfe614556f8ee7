"""Drafting a glossary from a domain's PDDL alone (``app.planning.draft``), the YAML keys read
as names, and what a domain without a worked example changes (prompts, example checks)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from app.benchmark.baselines import example_problem_pddl
from app.cli import main
from app.pipeline.prompts import extraction_messages, llm_pddl_messages
from app.planning import example_similarity, extract_with_rules
from app.planning.domains import DomainSpecError, load_domain, load_domain_dir, validate_spec
from app.planning.domains.yaml_text import load_yaml
from app.planning.draft import DraftError, draft_domain, draft_yaml, plural, say_task, words
from app.planning.model.errors import PDDLParseError
from app.planning.model.extraction import Extraction
from app.planning.model.pddl import parse_task

ROOT = Path(__file__).resolve().parents[3]
IPC = ROOT.parent / "shared" / "bench" / "ipc-classical"
needs_ipc = pytest.mark.skipif(not IPC.is_dir(), reason="../shared/bench/ipc-classical is absent")

DELIVERY = """
(define (domain delivery)
  (:requirements :strips :typing)
  (:types truck city - location)
  (:predicates (at ?t - truck ?l - location) (clear ?x - location) (handEmpty)
               (road ?from - location ?to - location) (visited ?c - city))
  (:action drive
    :parameters (?t - truck ?from - location ?to - location)
    :precondition (and (at ?t ?from) (road ?from ?to))
    :effect (and (at ?t ?to) (not (at ?t ?from)) (visited ?to)))
  (:action wait :parameters () :precondition (handEmpty) :effect (handEmpty)))
"""
DELIVERY_PROBLEM = """
(define (problem one) (:domain delivery)
  (:objects t1 - truck c1 c2 c3 - city)
  (:init (at t1 c1) (road c1 c2) (road c2 c3) (clear c3) (handEmpty))
  (:goal (and (at t1 c3) (visited c2))))
"""


def _data(text: str) -> dict[str, object]:
    data = load_yaml(text)
    assert isinstance(data, dict)
    return data


def test_names_become_words_nouns_and_plurals() -> None:
    assert words("at-robby") == ["at", "robby"]
    assert words("next_stage") == ["next", "stage"]
    # The parser lower-cases names; the PDDL text still spells the camelCase.
    assert words("handempty", DELIVERY) == ["hand", "empty"]
    assert [plural(n) for n in ("truck", "city", "box", "input variable", "day")] == [
        "trucks", "cities", "boxes", "input variables", "days"]
    assert [plural(n) for n in ("shelf", "person", "storage shelf", "roof")] == [
        "shelves", "people", "storage shelves", "roofs"]


def test_a_name_that_says_what_its_first_argument_is_says_only_where_it_is() -> None:
    """``crate-at ?c - crate``: "c1 is at s1", not "c1 is crate at s1". Where two predicates
    would both read so, each keeps its whole name (the reader could not tell them apart)."""
    pddl = """(define (domain shelving) (:requirements :strips :typing) (:types crate shelf robot)
      (:predicates (crate-at ?c - crate ?s - shelf) (stacked-on ?c - crate ?d - crate) ROBOT)
      (:action noop :parameters (?c - crate) :precondition (stacked-on ?c ?c) :effect (and)))"""
    _, spec = draft_domain(pddl.replace(" ROBOT", ""))
    assert {n: g.templates for n, g in spec.glossary.predicates.items()} == {
        "crate-at": ("{0} is at {1}",), "stacked-on": ("{0} is stacked on {1}",)}
    _, spec = draft_domain(pddl.replace("ROBOT", "(robot-at ?r - robot ?s - shelf)"))
    assert {n: g.templates for n, g in spec.glossary.predicates.items()} == {
        "crate-at": ("{0} is crate-at {1}",), "robot-at": ("{0} is robot-at {1}",),
        "stacked-on": ("{0} is stacked on {1}",)}


def test_templates_are_drafted_from_name_arity_and_parameters() -> None:
    text, spec = draft_domain(DELIVERY)
    predicates = {n: g.templates for n, g in spec.glossary.predicates.items()}
    assert predicates == {
        "at": ("{0} is at {1}",),
        "clear": ("{0} is clear",),
        "handempty": ("the hand is empty",),
        "road": ("there is a road from {0} to {1}",),
        "visited": ("{0} is visited",),
    }
    assert spec.glossary.types["city"].nouns == ("city", "cities")
    assert spec.glossary.types["city"].meaning == "a city, a kind of location"
    assert spec.glossary.actions["drive"].template == "drive {0} from {1} to {2}"
    assert spec.glossary.actions["wait"].template == "wait"
    assert spec.id == "delivery" and not spec.has_example
    # Every drafted entry says so in the stored yaml, and the glossary read from it knows.
    data = _data(text)
    for section in ("types", "predicates", "actions"):
        entries = data[section]
        assert isinstance(entries, dict) and entries
        assert all(entry["drafted"] is True for entry in entries.values()), section
    assert all(g.drafted for g in spec.glossary.predicates.values())
    assert "example" not in data


def test_each_drafted_template_reads_back_as_its_own_fact_only() -> None:
    _text, spec = draft_domain(DELIVERY)
    for name, gloss in spec.glossary.predicates.items():
        args = tuple(f"z{i}" for i in range(spec.model.predicates[name].arity))
        sentence = gloss.templates[0].format(*args)
        read = extract_with_rules(spec, f"{sentence}. Your goal is that {sentence}.").extraction
        assert {(f.predicate, f.args) for f in read.init} == {(name, args)}, sentence
        assert {(f.predicate, f.args) for f in read.goal} == {(name, args)}, sentence


def test_predicates_the_reader_cannot_tell_apart_get_their_whole_names() -> None:
    # Drafted naturally, both would read "{0} is clear".
    pddl = DELIVERY.replace("(clear ?x - location)", "(clear ?x - location) (is-clear ?x - city)")
    _text, spec = draft_domain(pddl)
    clear, is_clear = (spec.glossary.predicates[n].templates[0] for n in ("clear", "is-clear"))
    assert clear != is_clear and "is-clear" in is_clear
    read = extract_with_rules(spec, f"{clear.format('c1')}. {is_clear.format('c2')}.").extraction
    assert {(f.predicate, f.args) for f in read.init} == {("clear", ("c1",)),
                                                         ("is-clear", ("c2",))}


def test_the_example_problem_is_the_worked_example_said_in_the_templates() -> None:
    text, spec = draft_domain(DELIVERY, domain_id="my-delivery", example_problem=DELIVERY_PROBLEM)
    assert spec.id == "my-delivery" and spec.model.name == "delivery" and spec.has_example
    assert "t1 is at c1." in spec.example_task and "there is a road from c1 to c2." in (
        spec.example_task)
    assert "Your goal is that t1 is at c3." in spec.example_task
    assert _data(text)["example"]["drafted"] is True  # type: ignore[index]
    validate_spec(spec)  # Level 1 clean, solves, the plan validates
    read = extract_with_rules(spec, spec.example_task).extraction
    assert set(read.init) == set(spec.example_extraction.init)
    assert set(read.goal) == set(spec.example_extraction.goal)


def test_an_example_problem_that_is_no_conjunction_is_refused_with_the_fix() -> None:
    problem = DELIVERY_PROBLEM.replace("(:goal (and (at t1 c3) (visited c2)))",
                                       "(:goal (or (at t1 c3) (visited c2)))")
    with pytest.raises(DraftError, match=r"example_problem: .*conjunction of facts"):
        draft_yaml(DELIVERY, example_problem=problem)
    with pytest.raises(DraftError, match="example_problem: "):
        draft_yaml(DELIVERY, example_problem="(define (problem x) (:domain other))")


def test_the_id_defaults_to_the_pddl_name_and_must_be_valid() -> None:
    assert _data(draft_yaml(DELIVERY))["id"] == "delivery"
    assert _data(draft_yaml(DELIVERY, domain_id="trucks-2"))["id"] == "trucks-2"
    with pytest.raises(DraftError, match="'Trucks' is no valid domain id"):
        draft_yaml(DELIVERY, domain_id="Trucks")
    with pytest.raises(DraftError, match=r"domain name 'x\.y'"):
        draft_yaml(DELIVERY.replace("(domain delivery)", "(domain x.y)"))
    with pytest.raises(PDDLParseError):
        draft_yaml("(define (domain broken) (:predicates (p ?a))")


def test_the_domain_name_must_be_the_id_only_in_a_built_in_folder(tmp_path: Path) -> None:
    text = draft_yaml(DELIVERY, domain_id="courier")
    assert load_domain(DELIVERY, text).id == "courier"
    folder = tmp_path / "courier"
    folder.mkdir()
    (folder / "domain.pddl").write_text(DELIVERY, encoding="utf-8")
    (folder / "domain.yaml").write_text(text, encoding="utf-8")
    with pytest.raises(DomainSpecError, match=r"PDDL domain is named 'delivery'.*'courier'"):
        load_domain_dir(folder)


SWITCHES = """
(define (domain switches)
  (:predicates (on ?s) (off ?s) (yes) (no) (null ?s))
  (:action flip :parameters (?s) :precondition (off ?s) :effect (and (on ?s) (not (off ?s)))))
"""
SWITCHES_YAML = """
id: switches
title: Switches
description: Switches go on.
types: {}
predicates:
  on: {meaning: "{0} is on", templates: ["{0} is switched on"]}
  off: {meaning: "{0} is off", templates: ["{0} is switched off"]}
  yes: {meaning: "all is well", templates: ["all is well"]}
  no: {meaning: "nothing is well", templates: ["nothing is well"]}
  null: {meaning: "{0} is void", templates: ["{0} is void"]}
actions:
  flip: {meaning: flip a switch, template: "flip {0}"}
"""


def test_yaml_keys_are_names_not_booleans() -> None:
    assert set(yaml.safe_load(SWITCHES_YAML)["predicates"]) == {True, False, None}
    spec = load_domain(SWITCHES, SWITCHES_YAML)
    assert set(spec.glossary.predicates) == {"on", "off", "yes", "no", "null"}
    read = extract_with_rules(spec, "s1 is switched off. Your goal is that s1 is switched on.")
    assert [str(f) for f in read.extraction.goal] == ["(on s1)"]


@pytest.mark.parametrize("folder", sorted(p for p in (ROOT / "domains").iterdir() if p.is_dir()),
                         ids=lambda p: p.name)
def test_the_built_in_glossaries_load_as_before(folder: Path) -> None:
    def named(value: object) -> object:
        if isinstance(value, dict):
            return {str(k): named(v) for k, v in value.items()}
        if isinstance(value, list):
            return [named(v) for v in value]
        return value

    text = (folder / "domain.yaml").read_text(encoding="utf-8")
    assert load_yaml(text) == named(yaml.safe_load(text))


def test_an_action_template_missing_a_parameter_names_it_and_the_fix() -> None:
    text = draft_yaml(DELIVERY).replace("template: drive {0} from {1} to {2}",
                                        "template: drive {0} to {2}")
    with pytest.raises(DomainSpecError) as refused:
        load_domain(DELIVERY, text)
    message = str(refused.value)
    assert "action 'drive' template 'drive {0} to {2}' does not name {1} (?from)" in message
    assert "e.g. 'drive {0} to {2} from {1}'" in message
    twice = draft_yaml(DELIVERY).replace("- '{0} is at {1}'", "- '{0} is at {0}'")
    with pytest.raises(DomainSpecError, match=r"does not name \{1\} \(\?l\) and names \{0\} "
                                              r"\(\?t\) more than once"):
        load_domain(DELIVERY, twice)


def test_without_an_example_the_prompts_are_zero_shot_and_nothing_needs_one() -> None:
    _text, spec = draft_domain(DELIVERY)
    system = extraction_messages(spec, "t1 is at c1.")[0]["content"]
    assert "Example" not in system
    assert "road(location, location): there is a road from <0> to <1>" in system
    assert example_problem_pddl(spec) is None
    user = llm_pddl_messages(spec, "t1 is at c1.", None)[1]["content"]
    assert "Example" not in user and user.startswith("Task:")
    assert example_similarity(spec, Extraction(), "t1 is at c1.") is None
    validate_spec(spec)  # nothing to solve
    # With one, the prompt shows it.
    _text, shown = draft_domain(DELIVERY, example_problem=DELIVERY_PROBLEM)
    assert "Example task:\n" in extraction_messages(shown, "t1 is at c1.")[0]["content"]


def test_the_cli_prints_the_drafted_yaml(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                         ) -> None:
    domain, problem = tmp_path / "domain.pddl", tmp_path / "p.pddl"
    domain.write_text(DELIVERY, encoding="utf-8")
    problem.write_text(DELIVERY_PROBLEM, encoding="utf-8")
    assert main(["domain", "draft", str(domain), "--problem", str(problem), "--id", "cli-d"]) == 0
    printed = capsys.readouterr().out
    assert load_domain(DELIVERY, printed).id == "cli-d"
    assert load_domain(DELIVERY, printed).has_example
    domain.write_text("(define (domain broken)", encoding="utf-8")
    assert main(["domain", "draft", str(domain)]) == 2
    assert "duplex: error: could not parse the domain" in capsys.readouterr().err


def _ipc_domain(name: str) -> Path:
    folder = IPC / name
    return folder / "domain.pddl" if (folder / "domain.pddl").is_file() else (
        folder / "p01-domain.pddl")


@needs_ipc
@pytest.mark.parametrize("name", ["sokoban-sat08-strips", "miconic", "briefcaseworld", "tsp",
                                  "hanoi"])
def test_an_ipc_domain_drafts_and_its_problems_read_back(name: str) -> None:
    pddl = _ipc_domain(name).read_text(encoding="utf-8")
    _text, spec = draft_domain(pddl, example_problem=(IPC / name / "p01.pddl").read_text())
    validate_spec(spec)
    problem = parse_task(pddl, (IPC / name / "p02.pddl").read_text()).problem
    truth = Extraction.from_problem(problem)
    read = extract_with_rules(spec, say_task(spec, truth)).extraction
    assert set(read.init) == set(truth.init) and set(read.goal) == set(truth.goal)


def test_a_domain_with_a_numeric_function_drafts_a_template_for_its_value() -> None:
    # Before: DraftError "numeric functions (fuel) beyond total-cost": a task could not state
    # a number; now the extraction's numbers do, in the function's template.
    costs = DELIVERY.replace(":typing)", ":typing :action-costs)").replace(
        "(:action drive", "(:functions (fuel ?t - truck) (total-cost))\n  (:action drive")
    _text, spec = draft_domain(costs)
    assert spec.glossary.functions["fuel"].templates == ("the fuel of {0} is {1}",)


@needs_ipc
def test_a_domain_with_derived_predicates_drafts_and_its_example_validates() -> None:
    # Before: DraftError "derived predicates ... which the service's plan validator does not
    # check"; the validator now evaluates the axioms, and the worked example solves and
    # validates (its goal is the derived predicate blocked).
    folder = IPC / "philosophers"
    _text, spec = draft_domain((folder / "domain.pddl").read_text(encoding="utf-8"),
                               example_problem=(folder / "p01.pddl").read_text(encoding="utf-8"))
    validate_spec(spec)
    assert {f.predicate for f in spec.example_extraction.goal} == {"blocked"}
