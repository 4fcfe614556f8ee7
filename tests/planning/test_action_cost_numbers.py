"""Numeric action costs (issue 26, item 5): a task states how long a road is. The extraction
carries ``numbers``, the schema and the glossary (a template per function) say them, the mapper
writes them into :init, Level 1 checks them, the offline reader reads them, and the plan's cost
is the sum the problem's numbers give. Before, a domain with such a function was refused
("express them as predicates") and a task could never state one."""

from __future__ import annotations

from pathlib import Path

import pytest
from support.tasks import ROADS

from app.planning import extract_with_rules
from app.planning.check import check_extraction
from app.planning.corroborate import compare, cross_validate, second_reading
from app.planning.domains import DomainSpecError, load_domain, validate_spec
from app.planning.domains.schema import extraction_schema, schema_text
from app.planning.downward.solve import Outcome, SolverLimits, solve
from app.planning.draft import draft_domain, say_task
from app.planning.mapper import to_problem_pddl
from app.planning.model.diagnostics import Severity
from app.planning.model.extraction import Extraction, Number
from app.planning.model.pddl import parse_domain, parse_task
from app.planning.validate.validator import validate_texts

ROOT = Path(__file__).resolve().parents[2]
CAVEDIVING = ROOT.parent / "shared" / "bench" / "ipc-classical" / "cavediving"

PROBLEM = """(define (problem trip) (:domain roads)
  (:objects l1 l2 l3 - location t1 - vehicle)
  (:init (= (total-cost) 0) (at t1 l1)
         (road l1 l2) (road l2 l3) (road l1 l3)
         (= (road-length l1 l2) 5) (= (road-length l2 l3) 5) (= (road-length l1 l3) 20))
  (:goal (at t1 l3))
  (:metric minimize (total-cost)))
"""
YAML = """id: roads
title: Roads
description: A truck drives on roads of known lengths.
types:
  location: {meaning: a place, nouns: [location, locations]}
  vehicle: {meaning: a truck, nouns: [truck, trucks]}
predicates:
  road: {meaning: "a road leads from {0} to {1}", templates: ["a road leads from {0} to {1}"]}
  at: {meaning: "{0} is at {1}", templates: ["{0} is at {1}"]}
functions:
  road-length:
    meaning: "the road from {0} to {1} is {2} long"
    templates: ["the road from {0} to {1} is {2} long"]
actions:
  drive: {meaning: drive, template: "drive {0} from {1} to {2}"}
"""
TASK = ("l1, l2 and l3 are locations. t1 is a truck. t1 is at l1. A road leads from l1 to l2. "
        "A road leads from l2 to l3. A road leads from l1 to l3. The road from l1 to l2 is 5 "
        "long and the road from l2 to l3 is 5 long. The road from l1 to l3 is 20 long. "
        "Your goal is that t1 is at l3.")


def _truth() -> Extraction:
    return Extraction.from_problem(parse_task(ROADS, PROBLEM).problem)


def test_a_problems_numbers_map_to_its_init_and_back() -> None:
    truth = _truth()
    assert set(truth.numbers) == {Number("road-length", ("l1", "l2"), 5.0),
                                  Number("road-length", ("l2", "l3"), 5.0),
                                  Number("road-length", ("l1", "l3"), 20.0)}
    assert Extraction.from_json(truth.to_json()) == truth
    assert truth.to_json()["numbers"][0] == {"function": "road-length", "args": ["l1", "l2"],
                                             "value": 5}
    problem = to_problem_pddl(parse_domain(ROADS), truth)
    assert "    (= (road-length l1 l2) 5)\n" in problem and "(= (total-cost) 0)" in problem
    assert "(:metric minimize (total-cost))" in problem
    assert set(Extraction.from_problem(parse_task(ROADS, problem).problem).numbers) == set(
        truth.numbers)
    # A domain without functions keeps its JSON as it was: no "numbers" key.
    assert "numbers" not in Extraction().to_json()


def test_the_plan_costs_what_the_numbers_say() -> None:
    problem = to_problem_pddl(parse_domain(ROADS), _truth())
    result = solve(ROADS, problem, config="seq-opt-lmcut", limits=SolverLimits(time_limit_s=20))
    assert result.outcome is Outcome.SOLVED, result.message
    verdict = validate_texts(ROADS, problem, list(result.plan))
    assert verdict.valid and verdict.cost == result.cost == 10
    assert list(result.plan) == ["(drive t1 l1 l2)", "(drive t1 l2 l3)"]


def _codes(data: dict[str, object]) -> list[tuple[str, Severity]]:
    checked = check_extraction(parse_domain(ROADS), data)
    return [(d.code, d.severity) for d in checked.diagnostics
            if d.severity is not Severity.INFO or "number" in d.code]


def _with(numbers: list[dict[str, object]]) -> dict[str, object]:
    data = _truth().to_json()
    data["numbers"] = numbers
    return data


def _road(a: str, b: str, value: object) -> dict[str, object]:
    return {"function": "road-length", "args": [a, b], "value": value}


def test_level_1_keeps_sound_numbers_only() -> None:
    good = [_road("l1", "l2", 5), _road("l2", "l3", 5), _road("l1", "l3", 20)]
    assert _codes(_with(good)) == []
    assert _codes(_with([*good[:2], _road("l1", "l3", -1)]))[0] == ("invalid_number",
                                                                    Severity.ERROR)
    assert ("invalid_number", Severity.ERROR) in _codes(_with([*good[:2], _road("l1", "l3", 2.5)]))
    assert ("invalid_number", Severity.ERROR) in _codes(_with([*good, _road("l1", "x9", 3)]))
    assert ("invalid_number", Severity.ERROR) in _codes(_with([*good, {
        "function": "road-length", "args": ["l1"], "value": 3}]))
    assert ("unknown_function", Severity.ERROR) in _codes(_with([*good, {
        "function": "fuel", "args": [], "value": 3}]))
    assert ("contradictory_number", Severity.ERROR) in _codes(_with([*good, _road("l1", "l2", 6)]))
    assert ("duplicate_number", Severity.INFO) in _codes(_with([*good, _road("l1", "l2", 5)]))
    # No length at all: every drive would be dropped by the planner.
    assert ("missing_numbers", Severity.ERROR) in _codes(_with([]))
    # A road without a length: the planner will not drive it (a warning naming it).
    checked = check_extraction(parse_domain(ROADS), _with(good[:2]))
    unset = [d for d in checked.diagnostics if d.code == "unset_cost"]
    assert len(unset) == 1 and "(drive ...) needs (road-length l1 l3)" in unset[0].message
    assert unset[0].severity is Severity.WARNING


def test_the_schema_asks_for_numbers_where_the_domain_has_functions() -> None:
    schema = extraction_schema(parse_domain(ROADS))
    assert "numbers" in schema["required"]
    (variant,) = schema["properties"]["numbers"]["items"]["anyOf"]
    assert variant["properties"]["function"] == {"type": "string", "const": "road-length"}
    assert variant["properties"]["args"]["minItems"] == 2
    assert variant["properties"]["value"] == {"type": "integer", "minimum": 0}
    spec = load_domain(ROADS, YAML)
    assert "- road-length(location, location): the road from <0> to <1> is <2> long" in (
        schema_text(spec.model, spec.glossary))
    plain = extraction_schema(parse_domain(ROADS.replace(
        "(:functions (road-length ?from ?to - location) - number (total-cost) - number)",
        "(:functions (total-cost) - number)").replace(
        "(increase (total-cost) (road-length ?from ?to))", "(increase (total-cost) 1)")))
    assert "numbers" not in plain["properties"] and plain["required"] == ["objects", "init", "goal"]


def test_the_reader_reads_the_numbers_and_the_task_plans_at_its_cost() -> None:
    spec = load_domain(ROADS, YAML)
    result = extract_with_rules(spec, TASK)
    assert set(result.extraction.numbers) == set(_truth().numbers)
    assert set(result.extraction.init) == set(_truth().init)
    unread = [d for d in result.diagnostics if d.severity is not Severity.INFO]
    assert unread == []
    read = [d.message for d in result.diagnostics if d.code == "sentence_read"]
    assert any("(= (road-length l1 l2) 5), (= (road-length l2 l3) 5)" in m for m in read)
    checked = check_extraction(spec.model, result.extraction)
    assert checked.ok, checked.diagnostics
    problem = to_problem_pddl(spec.model, checked.extraction)
    solved = solve(ROADS, problem, config="seq-opt-lmcut", limits=SolverLimits(time_limit_s=20))
    assert solved.outcome is Outcome.SOLVED and solved.cost == 10


def test_a_glossary_glosses_every_function_with_its_value_slot() -> None:
    with pytest.raises(DomainSpecError, match="functions not glossed: road-length"):
        load_domain(ROADS, YAML.replace("functions:\n  road-length:", "unused:\n  road-length:"))
    with pytest.raises(DomainSpecError, match=r"does not name \{2\} \(value\)"):
        load_domain(ROADS, YAML.replace('templates: ["the road from {0} to {1} is {2} long"]',
                                        'templates: ["the road from {0} to {1} is long"]'))


def test_a_drafted_glossary_says_and_reads_the_numbers() -> None:
    _text, spec = draft_domain(ROADS, example_problem=PROBLEM)
    assert spec.glossary.functions["road-length"].templates == (
        "the road length from {0} to {1} is {2}",)
    assert spec.glossary.functions["road-length"].drafted
    assert "the road length from l1 to l3 is 20." in spec.example_task
    validate_spec(spec)
    read = extract_with_rules(spec, say_task(spec, _truth())).extraction
    assert set(read.numbers) == set(_truth().numbers)


@pytest.mark.skipif(not CAVEDIVING.is_dir(), reason="../shared/bench/ipc-classical is absent")
def test_an_ipc_domain_with_cost_functions_registers_and_reads_its_costs() -> None:
    # Before: DraftError "the domain declares numeric functions (hiring-cost, other-cost)".
    pddl = (CAVEDIVING / "domain.pddl").read_text(encoding="utf-8")
    _text, spec = draft_domain(pddl)
    validate_spec(spec)
    truth = Extraction.from_problem(
        parse_task(pddl, (CAVEDIVING / "p01.pddl").read_text(encoding="utf-8")).problem)
    read = extract_with_rules(spec, say_task(spec, truth)).extraction
    assert set(read.numbers) == set(truth.numbers) and len(truth.numbers) == 3
    assert check_extraction(spec.model, read).ok


def test_a_second_reading_that_reads_other_values_does_not_corroborate_the_cost() -> None:
    """The rules read the text's road lengths; a model that answers another length gets a plan
    that holds on both readings but costs what the text does not say: reported, and not
    corroborated."""
    spec = load_domain(ROADS, YAML)
    read = extract_with_rules(spec, TASK)
    truth = _truth()
    reading = second_reading(spec, read, read.extraction.to_json())
    assert reading.complete
    wrong = Extraction.from_json({**truth.to_json(), "numbers": [
        n.to_json() if n.args != ("l1", "l3") else {**n.to_json(), "value": 2}
        for n in truth.numbers]})
    agreed, _ = cross_validate(spec, compare(truth, reading), reading, ["(drive t1 l1 l3)"])
    assert agreed.agrees and agreed.corroborated
    seen, _ = cross_validate(spec, compare(wrong, reading), reading, ["(drive t1 l1 l3)"])
    assert seen.plan_holds is True and not seen.corroborated and not seen.agrees
    assert seen.numbers.only_model == ("(= (road-length l1 l3) 2)",)
    assert seen.numbers.only_reader == ("(= (road-length l1 l3) 20)",)
    assert "numeric values" in seen.disagreement()
    assert seen.to_json()["numbers"]["only_reader"] == ["(= (road-length l1 l3) 20)"]
