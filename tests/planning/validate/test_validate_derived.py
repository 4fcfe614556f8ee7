"""Derived predicates (``:derived``) in the validator (issue 26, item 5): every state holds the
stratified fixpoint of the axioms over its basic atoms, recomputed after each step. Checked on a
small hand-written domain with recursion and a negated derived predicate (known answers), and on
the IPC's philosophers, whose goal is a derived predicate, against Fast Downward's plans."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.planning.check import check_extraction
from app.planning.domains.schema import extraction_schema, schema_text
from app.planning.downward.solve import Outcome, SolverLimits, solve
from app.planning.model.diagnostics import Severity
from app.planning.model.pddl import parse_domain, parse_task
from app.planning.validate.axioms import UnstratifiedAxiomsError
from app.planning.validate.validator import execute_plan, validate_texts

ROOT = Path(__file__).resolve().parents[3]
PHILOSOPHERS = ROOT.parent / "shared" / "bench" / "ipc-classical" / "philosophers"

# reachable: the transitive closure of edge (recursive, positive); cut-off: a node that reaches
# nothing (negates reachable, so it sits in the stratum above).
ROADS = """(define (domain roads)
  (:requirements :strips :typing :negative-preconditions :equality :derived-predicates)
  (:types node)
  (:predicates (edge ?a ?b - node) (reachable ?a ?b - node) (cut-off ?a - node)
               (at ?a - node) (visited ?a - node) (rested))
  (:derived (reachable ?a ?b - node)
    (or (edge ?a ?b) (exists (?c - node) (and (reachable ?a ?c) (edge ?c ?b)))))
  (:derived (cut-off ?a - node) (not (exists (?b - node) (reachable ?a ?b))))
  (:action visit
    :parameters (?from ?to - node)
    :precondition (and (at ?from) (reachable ?from ?to))
    :effect (and (at ?to) (not (at ?from)) (visited ?to)))
  (:action build
    :parameters (?a ?b - node)
    :precondition (and (not (= ?a ?b)) (not (reachable ?a ?b)))
    :effect (edge ?a ?b))
  (:action rest
    :parameters (?a - node)
    :precondition (and (at ?a) (cut-off ?a))
    :effect (rested)))
"""
ROADS_PROBLEM = """(define (problem trip) (:domain roads)
  (:objects n1 n2 n3 n4 - node)
  (:init (edge n1 n2) (edge n2 n3) (at n1))
  (:goal (and (visited n3) (rested))))
"""


def _check(plan: list[str]) -> tuple[bool, int | None, tuple[str, ...], tuple[str, ...]]:
    result = validate_texts(ROADS, ROADS_PROBLEM, plan)
    return result.valid, result.failed_step, result.unsatisfied, result.unmet_goals


def test_a_derived_precondition_holds_through_the_recursion() -> None:
    # Before: PlanningError "the validator does not support derived predicates".
    assert _check(["(visit n1 n3)", "(rest n3)"]) == (True, None, (), ())


def test_a_negated_derived_predicate_is_read_in_the_stratum_above() -> None:
    assert _check(["(rest n1)"]) == (False, 1, ("(cut-off n1)",), ())
    assert _check(["(visit n1 n2)", "(visit n2 n1)"]) == (False, 2, ("(reachable n2 n1)",), ())


def test_derived_atoms_are_recomputed_after_every_step() -> None:
    # n3 is cut off until a road leaves it; then it is not, and resting there fails.
    assert _check(["(visit n1 n3)", "(build n3 n4)", "(rest n3)"]) == (
        False, 3, ("(cut-off n3)",), ())
    # A road that a derived atom already connects may not be built ((reachable n1 n3) holds).
    assert _check(["(build n1 n3)"]) == (False, 1, ("(not (reachable n1 n3))",), ())
    execution = execute_plan(parse_task(ROADS, ROADS_PROBLEM), ["(visit n1 n3)", "(build n3 n4)"])
    assert {("reachable", "n1", "n4"), ("cut-off", "n4")} <= execution.final_state
    assert ("cut-off", "n3") not in execution.final_state


def test_the_planners_plan_on_the_hand_written_domain_is_valid() -> None:
    result = solve(ROADS, ROADS_PROBLEM, limits=SolverLimits(time_limit_s=20))
    assert result.outcome is Outcome.SOLVED, result.message
    verdict = validate_texts(ROADS, ROADS_PROBLEM, list(result.plan))
    assert verdict.valid, verdict.reason


def test_axioms_that_negate_themselves_are_refused() -> None:
    cyclic = ROADS.replace(
        "(:derived (cut-off ?a - node) (not (exists (?b - node) (reachable ?a ?b))))",
        "(:derived (cut-off ?a - node) (not (reachable ?a ?a)))\n"
        "  (:derived (reachable ?a ?b - node) (and (= ?a ?b) (not (cut-off ?a))))")
    with pytest.raises(UnstratifiedAxiomsError, match="cut-off, reachable depend on their own "
                                                      "negation"):
        validate_texts(cyclic, ROADS_PROBLEM, ["(rest n1)"])


@pytest.mark.skipif(not PHILOSOPHERS.is_dir(), reason="../shared/bench/ipc-classical is absent")
@pytest.mark.parametrize("problem", ["p01", "p02"])
def test_the_planners_philosophers_plans_are_valid_and_a_shorter_one_is_not(problem: str) -> None:
    domain = (PHILOSOPHERS / "domain.pddl").read_text(encoding="utf-8")
    text = (PHILOSOPHERS / f"{problem}.pddl").read_text(encoding="utf-8")
    result = solve(domain, text, limits=SolverLimits(time_limit_s=30))
    assert result.outcome is Outcome.SOLVED, result.message
    plan = list(result.plan)
    verdict = validate_texts(domain, text, plan)
    assert verdict.valid, verdict.reason
    assert verdict.steps == len(plan) > 1
    # The goal is a derived atom (a deadlock): the plan's last step is what brings it about.
    short = validate_texts(domain, text, plan[:-1])
    assert not short.valid and short.failed_step is None and short.unmet_goals


def test_an_extraction_sets_no_derived_fact() -> None:
    model = parse_domain(ROADS)
    init = extraction_schema(model)["properties"]["init"]["items"]["anyOf"]
    goal = extraction_schema(model)["properties"]["goal"]["items"]["anyOf"]
    consts = {v["properties"]["predicate"]["const"] for v in init}
    assert "cut-off" not in consts and "reachable" not in consts and "edge" in consts
    assert "cut-off" in {v["properties"]["predicate"]["const"] for v in goal}
    assert "- cut-off(node) (derived from the other facts" in schema_text(model)
    # A derived fact an extractor states anyway is dropped by Level 1, with a warning: the
    # planner's translator refuses one in :init.
    checked = check_extraction(model, {
        "objects": [{"name": "n1", "type": "node"}],
        "init": [{"predicate": "at", "args": ["n1"]}, {"predicate": "cut-off", "args": ["n1"]}],
        "goal": [{"predicate": "rested", "args": []}]})
    assert [(f.predicate, f.args) for f in checked.extraction.init] == [("at", ("n1",))]
    assert [(d.code, d.severity) for d in checked.diagnostics] == [
        ("derived_init", Severity.WARNING)]
