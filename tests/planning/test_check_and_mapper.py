"""Level-1 checks, the mapper and the schema, on hand-made and benchmark extractions."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.planning.check import check_extraction, glued
from app.planning.domains.schema import extraction_schema, schema_text
from app.planning.mapper import to_problem_pddl
from app.planning.model.diagnostics import Severity
from app.planning.model.errors import ExtractionFormatError
from app.planning.model.extraction import Extraction, Fact, ObjectDecl
from app.planning.model.names import is_safe, make_safe
from app.planning.model.pddl import parse_domain, parse_task

BENCH = Path(__file__).resolve().parents[3] / "shared" / "bench"

BLOCKS = """
(define (domain bw)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block) (ontable ?x - block) (clear ?x - block)
               (handempty) (holding ?x - block))
  (:action pick-up :parameters (?x - block)
    :precondition (and (clear ?x) (ontable ?x) (handempty))
    :effect (and (not (ontable ?x)) (not (clear ?x)) (not (handempty)) (holding ?x))))
"""

TYPED = """
(define (domain tools)
  (:requirements :strips :typing)
  (:types tool room - object hammer - tool)
  (:constants wrench - tool)
  (:predicates (at ?t - tool ?r - room) (heavy ?h - hammer) (linked ?a - room ?b - room))
  (:action noop :parameters (?r - room) :precondition (linked ?r ?r) :effect (linked ?r ?r)))
"""


def codes(result: object) -> list[str]:
    return [d.code for d in result.diagnostics]  # type: ignore[attr-defined]


def test_case_whitespace_and_synonyms_are_normalised() -> None:
    model = parse_domain(BLOCKS)
    raw = {
        "objects": [{"name": " B1 ", "type": "Block"}, {"name": "b2", "type": "block"}],
        "init": [{"predicate": "OnTable", "args": ["B1"]}, {"predicate": "on_table", "args": ["b2"]},
                 {"predicate": "hand-empty", "args": []}],
        "goal": [{"predicate": "on", "args": ["b1", "b2"]}],
    }
    result = check_extraction(model, raw)
    assert result.ok
    assert result.extraction.objects == (ObjectDecl("b1", "block"), ObjectDecl("b2", "block"))
    assert Fact("ontable", ("b2",)) in result.extraction.init
    assert Fact("handempty") in result.extraction.init
    assert "predicate_normalised" in codes(result)


def test_unknown_keys_duplicates_arity_and_unknown_predicates_are_reported() -> None:
    model = parse_domain(BLOCKS)
    raw = {
        "objects": [{"name": "b1", "type": "block", "colour": "red"}],
        "init": [{"predicate": "clear", "args": ["b1"]}, {"predicate": "clear", "args": ["b1"]},
                 {"predicate": "on", "args": ["b1"]}, {"predicate": "levitating", "args": ["b1"]}],
        "goal": [{"predicate": "holding", "args": ["b1"]}],
        "notes": "hi",
    }
    result = check_extraction(model, raw)
    got = codes(result)
    assert got.count("unknown_key") == 2
    assert "duplicate_fact" in got and "wrong_arity" in got and "unknown_predicate" in got
    assert not result.ok
    assert result.extraction.init == (Fact("clear", ("b1",)),)


def test_missing_types_are_inferred_but_undeclared_objects_are_never_declared() -> None:
    model = parse_domain(BLOCKS)
    raw = {"objects": [{"name": "b1"}, {"name": "b3"}],
           "init": [{"predicate": "on", "args": ["b1", "b2"]},
                    {"predicate": "clear", "args": ["b3"]}],
           "goal": [{"predicate": "clear", "args": ["b2"]}, {"predicate": "clear", "args": ["b1"]}]}
    result = check_extraction(model, raw)
    assert not result.ok
    assert set(result.extraction.objects) == {ObjectDecl("b1", "block"), ObjectDecl("b3", "block")}
    undeclared = [d for d in result.diagnostics if d.code == "undeclared_object"]
    assert [d.subject for d in undeclared] == [("b2",)]
    assert undeclared[0].severity is Severity.ERROR and "'block'" in undeclared[0].message
    # Every fact about the undeclared name is dropped, not kept with an invented declaration.
    assert result.extraction.init == (Fact("clear", ("b3",)),)
    assert result.extraction.goal == (Fact("clear", ("b1",)),)
    assert "type_inferred" in codes(result)


@pytest.mark.parametrize("glued", ["b1, b2, b3", "b1 b2", "type':'room'}]}} #1.1.1", "[b1]",
                                   '"b1"', "b1;b2", "at-robby at-robby-robot-robot"])
def test_glued_arguments_are_refused_with_what_came_in(glued: str) -> None:
    model = parse_domain(BLOCKS)
    raw = {"objects": [{"name": "b1", "type": "block"}, {"name": glued, "type": "block"}],
           "init": [{"predicate": "holding", "args": [glued]}, {"predicate": "clear",
                                                                 "args": ["b1"]}],
           "goal": [{"predicate": "on-table", "args": [glued]}]}
    result = check_extraction(model, raw)
    assert not result.ok
    assert [o.name for o in result.extraction.objects] == ["b1"]
    assert result.extraction.init == (Fact("clear", ("b1",)),)
    assert result.extraction.goal == ()
    refused = [d for d in result.diagnostics if d.code in {"glued_argument", "glued_object_name"}]
    assert {d.code for d in refused} == {"glued_argument", "glued_object_name"}
    assert all(d.severity is Severity.ERROR and repr(glued) in d.message for d in refused)


def test_constants_are_never_redeclared_and_types_checked() -> None:
    model = parse_domain(TYPED)
    raw = {
        "objects": [{"name": "wrench", "type": "tool"}, {"name": "kitchen", "type": "room"},
                    {"name": "h1", "type": "hammer"}],
        "init": [{"predicate": "at", "args": ["wrench", "kitchen"]},
                 {"predicate": "heavy", "args": ["kitchen"]}],
        "goal": [{"predicate": "at", "args": ["h1", "kitchen"]}],
    }
    result = check_extraction(model, raw)
    assert "constant_redeclared" in codes(result)
    assert "argument_type_mismatch" in codes(result)
    assert all(o.name != "wrench" for o in result.extraction.objects)
    text = to_problem_pddl(model, result.extraction)
    parsed = parse_task(TYPED, text)
    assert "wrench" not in parsed.problem.objects


def test_unknown_type_inferred_from_facts_or_reported() -> None:
    model = parse_domain(TYPED)
    raw = {"objects": [{"name": "r1", "type": "chamber"}, {"name": "t9", "type": "gizmo"}],
           "init": [{"predicate": "linked", "args": ["r1", "r1"]}],
           "goal": [{"predicate": "linked", "args": ["r1", "r1"]}]}
    result = check_extraction(model, raw)
    assert ObjectDecl("r1", "room") in result.extraction.objects
    assert [d.severity for d in result.diagnostics if d.code == "unknown_type"] == [Severity.ERROR]


@pytest.mark.parametrize(
    "hostile",
    ["b1) (:goal (and))", "b1;comment", "a b", "блок", "and", "?x", "1st", "(", "x" * 500, "-"],
)
def test_hostile_names_cannot_inject_pddl(hostile: str) -> None:
    model = parse_domain(BLOCKS)
    raw = {"objects": [{"name": hostile, "type": "block"}, {"name": "b2", "type": "block"}],
           "init": [{"predicate": "clear", "args": [hostile]}],
           "goal": [{"predicate": "on", "args": [hostile, "b2"]},
                    {"predicate": "clear", "args": ["b2"]}]}
    result = check_extraction(model, raw)
    names = [o.name for o in result.extraction.objects]
    assert all(is_safe(n) for n in names)
    parsed = parse_task(BLOCKS, to_problem_pddl(model, result.extraction))
    if glued(hostile):
        # Refused outright: nothing of it reaches the PDDL.
        assert names == ["b2"] and not result.ok
        assert len(parsed.problem.objects) == 1
        assert parsed.problem.goal is not None and len(parsed.problem.goal) == 1
        return
    assert len(set(names)) == 2
    assert len(parsed.problem.objects) == 2
    assert parsed.problem.goal is not None and len(parsed.problem.goal) == 2


def test_rewrites_never_merge_distinct_names() -> None:
    model = parse_domain(BLOCKS)
    raw = {"objects": [{"name": "b.1", "type": "block"}, {"name": "b_1", "type": "block"}],
           "init": [], "goal": [{"predicate": "on", "args": ["b.1", "b_1"]}]}
    result = check_extraction(model, raw)
    names = [o.name for o in result.extraction.objects]
    assert "b_1" in names and len(set(names)) == 2
    assert result.renamed["b.1"] != "b_1"
    assert make_safe("and") == "x_and"


def test_empty_goal_negated_init_and_contradictions() -> None:
    model = parse_domain(BLOCKS)
    assert "empty_goal" in codes(check_extraction(model, {"objects": [], "init": [], "goal": []}))
    raw = {"objects": [{"name": "b1", "type": "block"}],
           "init": [{"predicate": "clear", "args": ["b1"], "negated": True}],
           "goal": [{"predicate": "clear", "args": ["b1"]},
                    {"predicate": "clear", "args": ["b1"], "negated": True}]}
    got = codes(check_extraction(model, raw))
    assert "negated_init" in got and "contradictory_goal" in got


@pytest.mark.parametrize("bad", [[], "x", {"objects": "b1"}, {"init": [{"args": []}]},
                                 {"goal": [{"predicate": "on", "args": "b1"}]}])
def test_malformed_extractions_raise_format_errors(bad: object) -> None:
    with pytest.raises(ExtractionFormatError):
        check_extraction(parse_domain(BLOCKS), bad)


def test_mapper_is_canonical_and_adds_costs() -> None:
    model = parse_domain(BLOCKS)
    a = Extraction(objects=(ObjectDecl("b2", "block"), ObjectDecl("b1", "block")),
                   init=(Fact("clear", ("b2",)), Fact("handempty")),
                   goal=(Fact("holding", ("b1",)), Fact("clear", ("b1",), negated=True)))
    b = Extraction(objects=tuple(reversed(a.objects)), init=tuple(reversed(a.init)),
                   goal=tuple(reversed(a.goal)))
    assert to_problem_pddl(model, a) == to_problem_pddl(model, b)
    with pytest.raises(ExtractionFormatError):
        to_problem_pddl(model, Extraction(objects=(ObjectDecl("b 1", "block"),)))
    floortile = (BENCH / "llmp" / "floortile" / "domain.pddl").read_text()
    cost_model = parse_domain(floortile)
    text = to_problem_pddl(cost_model, Extraction())
    assert "(= (total-cost) 0)" in text and "(:metric minimize (total-cost))" in text


def _suite_problems() -> list[tuple[Path, Path]]:
    pairs = []
    for domain in sorted(BENCH.glob("**/domain.pddl")):
        if domain.parent.name in {"tyreworld", "laundry"}:
            continue
        pairs.extend((domain, p) for p in sorted(domain.parent.glob("p[0-9]*.pddl")))
    tyre = BENCH / "llmp" / "tyreworld"
    pairs.extend((tyre / "domain_constants.pddl", p)
                 for p in sorted((tyre / "gt_without_constants").glob("p*.pddl")))
    return pairs


@pytest.mark.parametrize(("domain", "problem"), _suite_problems(),
                         ids=lambda p: f"{p.parent.name}/{p.name}")
def test_round_trip_ground_truth_to_extraction_to_pddl(domain: Path, problem: Path) -> None:
    domain_text = domain.read_text()
    original = parse_task(domain_text, problem.read_text())
    result = check_extraction(original.domain, Extraction.from_problem(original.problem).to_json())
    assert result.ok, result.diagnostics
    mapped = parse_task(domain_text, to_problem_pddl(original.domain, result.extraction))
    assert dict(mapped.problem.objects) == dict(original.problem.objects)
    assert set(mapped.problem.init) == set(original.problem.init)
    assert set(mapped.problem.goal or ()) == set(original.problem.goal or ())


def test_schema_enumerates_types_predicates_and_bounds() -> None:
    model = parse_domain((BENCH / "llmp" / "storage" / "domain.pddl").read_text())
    schema = extraction_schema(model)
    props = schema["properties"]
    assert set(props["objects"]["items"]["properties"]["type"]["enum"]) == set(model.types) - {
        "object"}
    variants = props["init"]["items"]["anyOf"]
    by_name = {v["properties"]["predicate"]["const"]: v for v in variants}
    assert set(by_name) == set(model.predicates)
    assert by_name["in"]["properties"]["args"]["minItems"] == 2
    assert all("maxItems" in props[k] for k in ("objects", "init", "goal"))
    text = schema_text(model)
    assert "in(storearea|crate, place)" in text


def test_a_goal_fact_dropped_is_an_error_of_its_own() -> None:
    """A goal left smaller than extracted is another task: say so, whatever dropped the fact."""
    model = parse_domain(BLOCKS)
    raw = {"objects": [{"name": "b1", "type": "block"}, {"name": "b2", "type": "block"}],
           "init": [{"predicate": "clear", "args": ["b1"]}],
           "goal": [{"predicate": "on", "args": ["b1", "b2"]},
                    {"predicate": "on", "args": ["b2", "b9"]},
                    {"predicate": "on", "args": ["b1", "b2"]}]}
    result = check_extraction(model, raw)
    dropped = [d for d in result.diagnostics if d.code == "goal_facts_dropped"]
    assert len(dropped) == 1 and dropped[0].message.startswith("1 goal fact(s)")
    assert result.extraction.goal == (Fact("on", ("b1", "b2")),)
    raw["goal"] = raw["goal"][:1] + raw["goal"][2:]  # only a duplicate goes: nothing is lost
    assert "goal_facts_dropped" not in codes(check_extraction(model, raw))
