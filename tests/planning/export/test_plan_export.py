"""Plan export: the structured plan checked against the validator on the shared suites and on a
small ADL domain, the PDDL plan file read back, the JSON against its schema, and the behaviour
tree read by BehaviorTree.CPP's conventions (the real library's run is in test_plan_export_btcpp)."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from plan_export_support import (
    LAMPS_DOMAIN,
    LAMPS_PLAN,
    LAMPS_PROBLEM,
    SUITES,
    check_against_validator,
    check_tree_conventions,
    problem_file,
    solved,
)

from app.planning.domains.spec import load_domain_dir
from app.planning.downward.solve import Outcome, solve
from app.planning.export import (
    PLAN_JSON_SCHEMA,
    Argument,
    BehaviorTreeExportError,
    CompoundCondition,
    InvalidPlanError,
    StructuredPlan,
    StructuredStep,
    port_names,
    split_precondition,
    structured_plan,
    to_behavior_tree,
    to_json,
    to_pddl_plan,
)
from app.planning.model.errors import PlanSyntaxError
from app.planning.model.pddl import Atom, Literal, ParsedTask, parse_task, rename_problem_domain
from app.planning.model.plan_text import parse_plan
from app.planning.validate.validator import validate_plan

ROOT = Path(__file__).resolve().parents[3]
needs_bench = pytest.mark.skipif(not SUITES, reason="the shared benchmark suites are not here")



def _lamps() -> ParsedTask:
    return parse_task(LAMPS_DOMAIN, LAMPS_PROBLEM)


def _atoms(*texts: str) -> tuple[Atom, ...]:
    return tuple(Atom(t.split()[0], tuple(t.split()[1:])) for t in texts)


def _blocks() -> tuple[ParsedTask, tuple[str, ...]]:
    found = solved(ROOT.parent / "shared" / "bench" / "llmp" / "blocksworld", "p03")
    assert found is not None, "the planner solves blocksworld p03"
    return found


# --- the structured plan ------------------------------------------------------------------------


@needs_bench
@pytest.mark.parametrize("suite", SUITES, ids=[s.name for s in SUITES])
def test_structured_plan_matches_the_validator_on_each_suite(suite: Path) -> None:
    # p01 of each suite here; every problem of every suite in the slow sweep below.
    if suite.name == "floortile":
        pytest.skip("floortile p01 takes the planner about 20 s: the slow sweep checks it")
    found = solved(suite, "p01")
    if found is None:
        pytest.skip(f"{suite.name} p01 not solved within the limit")
    sp = check_against_validator(*found)
    check_tree_conventions(to_behavior_tree(sp, checks=True), sp, checks=True)


@pytest.mark.slow
@needs_bench
@pytest.mark.parametrize("suite", SUITES, ids=[s.name for s in SUITES])
def test_structured_plan_matches_the_validator_on_every_problem(suite: Path) -> None:
    # floortile's ground truths are hard for the planner itself (shared/bench/README.md): p01
    # solves in about 20 s, most others not in minutes.
    names = ["p01"] if suite.name == "floortile" else [f"p{i:02d}" for i in range(1, 11)]
    checked, unsolved = 0, []
    for name in names:
        found = solved(suite, name, time_limit_s=60.0 if suite.name == "floortile" else 10.0)
        if found is None:
            unsolved.append(name)
            continue
        sp = check_against_validator(*found)
        check_tree_conventions(to_behavior_tree(sp, checks=True), sp, checks=True)
        checked += 1
    # The planner, not the export, leaves some out on a loaded machine (termes p05 and p06 took
    # over 10 s here): each suite must still have plans checked.
    assert checked >= 1, f"no plan to check: none solved within the limit ({unsolved})"


def test_conditional_effects_show_the_branch_taken() -> None:
    sp = check_against_validator(_lamps(), LAMPS_PLAN)
    toggle_off, toggle_on, inspect, refresh, swap, finish = sp.steps
    assert (toggle_off.adds, toggle_off.deletes) == ((), _atoms("lit a"))
    assert (toggle_on.adds, toggle_on.deletes) == (_atoms("lit a"), ())
    # forall with when: only the broken lamp gets checked.
    assert (inspect.adds, inspect.deletes) == (_atoms("checked b"), ())
    # Deleted and added: the translator keeps only the add (add wins), the state does not change.
    assert (refresh.adds, refresh.deletes) == (_atoms("lit a"), ())
    assert (refresh.added, refresh.removed) == ((), ())
    assert (swap.added, swap.removed) == (_atoms("lit b"), _atoms("lit a"))
    assert toggle_off.preconditions == (Literal(Atom("broken", ("a",)), negated=True),)
    assert swap.preconditions == (
        Literal(Atom("=", ("a", "b")), negated=True), Literal(Atom("lit", ("a",))))
    assert finish.preconditions == (
        CompoundCondition("(forall (?l - lamp) (or (lit ?l) (not (broken ?l))))"),)
    assert swap.arguments == (
        Argument("?x", "a", "lamp", ("lamp",)), Argument("?y", "b", "lamp", ("lamp",)))
    assert sp.initial_state == _atoms("broken b", "lit a")
    assert sp.state_at(6) == frozenset(_atoms("broken b", "checked b", "done", "lit b"))
    assert (sp.cost, sp.unit_cost) == (6, True)


def test_state_at_is_bounded() -> None:
    sp = structured_plan(_lamps(), LAMPS_PLAN)
    assert sp.state_at(0) == frozenset(sp.initial_state)
    for k in (-1, 7):
        with pytest.raises(IndexError):
            sp.state_at(k)


def test_an_invalid_plan_names_the_failing_step() -> None:
    with pytest.raises(InvalidPlanError, match=r"Step 2 \(toggle b\)") as caught:
        structured_plan(_lamps(), ["(toggle a)", "(toggle b)", "(finish)"])
    assert caught.value.result.failed_step == 2
    assert caught.value.result.unsatisfied == ("(not (broken b))",)
    assert caught.value.code == "invalid_plan"
    with pytest.raises(InvalidPlanError, match="goal is not reached") as short:
        structured_plan(_lamps(), LAMPS_PLAN[:-1])
    assert short.value.result.unmet_goals == ("(done)",)
    with pytest.raises(InvalidPlanError, match="unknown action 'fly'"):
        structured_plan(_lamps(), ["(fly a)"])
    with pytest.raises(PlanSyntaxError):
        structured_plan(_lamps(), "toggle a,")


@needs_bench
def test_plain_words_come_from_the_glossary() -> None:
    spec = load_domain_dir(ROOT / "domains" / "blocksworld")
    suite = ROOT.parent / "shared" / "bench" / "llmp" / "blocksworld"
    problem = rename_problem_domain(problem_file(suite, "p03").read_text(), spec.model.name)
    task = parse_task(spec.pddl_text, problem)
    result = solve(spec.pddl_text, problem)
    assert result.outcome is Outcome.SOLVED and result.plan
    plan = result.plan
    worded = structured_plan(task, plan, glossary=spec.glossary)
    assert all(s.text and not s.text.startswith("(") for s in worded.steps)
    assert worded.steps[0].text != worded.steps[0].pddl
    assert all(s.text is None for s in structured_plan(task, plan).steps)


def test_split_precondition_flattens_conjunctions_only() -> None:
    assert split_precondition("(and)") == ()
    assert split_precondition("(and (a x) (and (not (b x y)) (c)) (a x))") == (
        Literal(Atom("a", ("x",))), Literal(Atom("b", ("x", "y")), negated=True),
        Literal(Atom("c", ())))
    assert split_precondition("(or (a x) (b))") == (CompoundCondition("(or (a x) (b))"),)
    assert split_precondition("(not (= x y))") == (Literal(Atom("=", ("x", "y")), negated=True),)
    for bad in ("(a x", "(a) (b)", ""):
        with pytest.raises(ValueError):
            split_precondition(bad)


# --- the exports ----------------------------------------------------------------------------------

_FD_COST_LINE = re.compile(r"; cost = (\d+) \((unit|general) cost\)\n\Z")


@needs_bench
def test_pddl_plan_reads_back_and_ends_with_the_cost_line() -> None:
    task, plan = _blocks()
    text = to_pddl_plan(structured_plan(task, plan))
    assert [str(s) for s in parse_plan(text)] == list(plan)
    match = _FD_COST_LINE.search(text)
    assert match and match.groups() == (str(len(plan)), "unit")
    assert validate_plan(task, text).valid


ROADS_DOMAIN = """
(define (domain roads)
  (:requirements :strips :typing :action-costs)
  (:types town)
  (:predicates (at ?t - town) (road ?a ?b - town) (rested))
  (:functions (road-length ?a ?b - town) (total-cost))
  (:action drive
    :parameters (?from ?to - town)
    :precondition (and (at ?from) (road ?from ?to))
    :effect (and (not (at ?from)) (at ?to) (increase (total-cost) (road-length ?from ?to))))
  (:action rest
    :parameters ()
    :effect (and (rested) (increase (total-cost) 2))))
"""
ROADS_PROBLEM = """
(define (problem trip) (:domain roads)
  (:objects x y z - town)
  (:init (at x) (road x y) (road y z) (= (road-length x y) 7) (= (road-length y z) 3)
         (= (total-cost) 0))
  (:goal (and (at z) (rested)))
  (:metric minimize (total-cost)))
"""


def test_pddl_plan_of_a_domain_with_action_costs_says_general_cost() -> None:
    task = parse_task(ROADS_DOMAIN, ROADS_PROBLEM)
    sp = check_against_validator(task, ("(drive x y)", "(rest)", "(drive y z)"))
    assert [s.cost for s in sp.steps] == [7, 2, 3] and not sp.unit_cost
    text = to_pddl_plan(sp)
    assert text.endswith("(drive y z)\n; cost = 12 (general cost)\n")
    assert validate_plan(task, text).cost == 12


def test_the_empty_plan_exports() -> None:
    task = parse_task(LAMPS_DOMAIN, LAMPS_PROBLEM.replace("(done) (checked b) ", ""))
    sp = structured_plan(task, [])
    assert to_pddl_plan(sp) == "; cost = 0 (unit cost)\n"
    assert to_json(sp)["steps"] == []
    check_tree_conventions(to_behavior_tree(sp, checks=True), sp, checks=True)


def test_json_follows_its_schema_and_replays_to_the_states() -> None:
    jsonschema_rs = pytest.importorskip("jsonschema_rs")
    sp = structured_plan(_lamps(), LAMPS_PLAN)
    data = json.loads(json.dumps(to_json(sp)))
    validator = jsonschema_rs.validator_for(PLAN_JSON_SCHEMA)
    assert validator.is_valid(data)
    assert not validator.is_valid({**data, "steps": [{**data["steps"][0], "cost": "1"}]})
    state = {(f["predicate"], *f["args"]) for f in data["initial_state"]}
    for k, step in enumerate(data["steps"], start=1):
        state -= {(f["predicate"], *f["args"]) for f in step["state_change"]["removed"]}
        state |= {(f["predicate"], *f["args"]) for f in step["state_change"]["added"]}
        assert state == set(sp.states[k])
    assert data["steps"][4]["preconditions"][0] == {
        "kind": "literal", "pddl": "(not (= a b))", "predicate": "=", "args": ["a", "b"],
        "negated": True}
    assert data["steps"][5]["preconditions"][0]["kind"] == "compound"


def test_json_names_the_objects_with_their_types_and_the_domains_picture() -> None:
    data = to_json(structured_plan(_lamps(), LAMPS_PLAN))
    assert data["objects"] == [{"name": "a", "type": "lamp"}, {"name": "b", "type": "lamp"}]
    assert data["picture"] == "state"  # no glossary: the view any domain has


def test_the_picture_is_the_glossarys_not_guessed_from_predicate_names() -> None:
    """Barman's predicates include blocksworld's ``holding`` and ``ontable``: the old guess drew
    its shakers as towers. Each domain now names its picture, and the rest get the state view."""
    pictures = {name: load_domain_dir(ROOT / "domains" / name).glossary.picture.value
                for name in ("blocksworld", "grippers", "visitall", "floortile", "barman")}
    assert pictures == {"blocksworld": "blocks", "grippers": "rooms", "visitall": "grid",
                        "floortile": "grid", "barman": "state"}


def test_an_unknown_picture_names_the_ones_there_are() -> None:
    from app.planning.domains.glossary import GlossaryError, parse_glossary

    with pytest.raises(GlossaryError, match="picture 'towers' is not one of state, blocks"):
        parse_glossary({"picture": "towers"})


@pytest.mark.parametrize("checks", [False, True])
def test_behavior_tree_follows_the_library_conventions(checks: bool) -> None:
    sp = structured_plan(_lamps(), LAMPS_PLAN)
    xml = to_behavior_tree(sp, checks=checks)
    assert xml.startswith('<?xml version="1.0" encoding="UTF-8"?>\n<root BTCPP_format="4"')
    check_tree_conventions(xml, sp, checks=checks)
    if checks:
        assert '<Inverter name="(not (broken a))">' in xml
        assert "Holds_=" not in xml  # equality holds by the objects alone


def _one_step_plan(value: str, parameter: str = "?ob") -> StructuredPlan:
    step = StructuredStep(
        number=1, action="pick", arguments=(Argument(parameter, value, "thing", ("thing",)),),
        preconditions=(Literal(Atom("at", (value,))),), adds=(), deletes=(), cost=1, added=(),
        removed=())
    return StructuredPlan(domain="d", problem="p", initial_state=(), steps=(step,), cost=1,
                          unit_cost=True, predicate_parameters={"at": ("?x",)}, states=())


def test_behavior_tree_escapes_what_xml_would_misread() -> None:
    awkward = 'a<b>&"c\''
    xml = to_behavior_tree(_one_step_plan(awkward), checks=True)
    root = ET.fromstring(xml)
    assert root.find(".//Action").get("ob") == awkward  # type: ignore[union-attr]
    assert root.find(".//Condition").get("x") == awkward  # type: ignore[union-attr]
    with pytest.raises(BehaviorTreeExportError, match="blackboard"):
        to_behavior_tree(_one_step_plan("{ob}"))


def test_port_names_avoid_what_the_library_reserves() -> None:
    assert port_names(["?ob", "?underob"]) == ("ob", "underob")
    assert port_names(["?name", "?1st", "?x"]) == ("arg1", "arg2", "x")
    assert port_names(["?arg2", "?name"]) == ("arg2", "arg2_")
    xml = to_behavior_tree(_one_step_plan("b1", parameter="?name"))
    assert ET.fromstring(xml).find(".//Action").attrib == {  # type: ignore[union-attr]
        "ID": "pick", "name": "step 1", "arg1": "b1"}
