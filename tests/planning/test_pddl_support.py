"""What the service reads of PDDL as the IPC writes it, and what it refuses by name (issue 26,
item 5): requirements beyond the planner's, and goals that no extraction can state."""

from __future__ import annotations

import pytest
from support.tasks import LAMPS_DOMAIN

from app.planning.draft import ExampleGoalError, draft_yaml
from app.planning.model import (
    Extraction,
    GoalNotConjunctiveError,
    UnsupportedRequirementError,
    parse_domain,
    parse_task,
)

LAMPS = LAMPS_DOMAIN.replace("(:requirements :strips :typing)",
                            "(:requirements :strips :typing{extra})")
"""The lamps domain with room for more requirements (``LAMPS.format(extra=...)``)."""
PROBLEM = """(define (problem p) (:domain lamps){requirements}
  (:objects l1 l2 - lamp)
  (:init (dark l1) (dark l2))
  (:goal {goal}))
"""


def _problem(goal: str, requirements: str = "") -> str:
    return PROBLEM.format(goal=goal, requirements=requirements)


@pytest.mark.parametrize(("extra", "named"), [
    (" :durative-actions", (":durative-actions",)),
    (" :numeric-fluents :timed-initial-literals", (":numeric-fluents", ":timed-initial-literals")),
])
def test_a_domain_requirement_beyond_the_planner_is_refused_by_name(
        extra: str, named: tuple[str, ...]) -> None:
    with pytest.raises(UnsupportedRequirementError) as caught:
        parse_domain(LAMPS.format(extra=extra))
    assert caught.value.code == "unsupported_requirement"
    assert caught.value.requirements == named
    assert f"the domain requires {named[0]}" in str(caught.value)


def test_a_problem_requirement_beyond_the_planner_is_refused_by_name() -> None:
    problem = _problem("(lit l1)", "\n  (:requirements :preferences)")
    with pytest.raises(UnsupportedRequirementError) as caught:
        parse_task(LAMPS.format(extra=""), problem)
    assert caught.value.requirements == (":preferences",)
    assert "the problem requires :preferences (soft goals)" in str(caught.value)


def test_every_requirement_the_ipc_uses_classically_is_read() -> None:
    extra = (" :adl :negative-preconditions :equality :conditional-effects :action-costs"
             " :derived-predicates :universal-preconditions :existential-preconditions")
    assert ":action-costs" in parse_domain(LAMPS.format(extra=extra)).requirements


@pytest.mark.parametrize(("goal", "connectives"), [
    ("(or (lit l1) (lit l2))", ("or",)),
    ("(imply (lit l1) (lit l2))", ("or",)),
    ("(forall (?l - lamp) (lit ?l))", ("forall",)),
    ("(and (lit l1) (exists (?l - lamp) (dark ?l)))", ("exists",)),
])
def test_a_goal_beyond_a_conjunction_of_literals_is_refused_with_its_connectives(
        goal: str, connectives: tuple[str, ...]) -> None:
    problem = parse_task(LAMPS.format(extra=" :adl"), _problem(goal)).problem
    with pytest.raises(GoalNotConjunctiveError) as caught:
        Extraction.from_problem(problem)
    assert caught.value.connectives == connectives
    assert f"uses '{connectives[0]}' beyond a conjunction of literals" in str(caught.value)


def test_a_conjunctive_goal_still_reads() -> None:
    problem = parse_task(LAMPS.format(extra=""), _problem("(and (lit l1) (not (dark l2)))"))
    goal = Extraction.from_problem(problem.problem).goal
    assert [(f.predicate, f.args, f.negated) for f in goal] == [
        ("lit", ("l1",), False), ("dark", ("l2",), True)]


def test_drafting_from_an_example_whose_goal_is_a_disjunction_is_a_typed_refusal() -> None:
    with pytest.raises(ExampleGoalError) as caught:
        draft_yaml(LAMPS.format(extra=" :adl"),
                   example_problem=_problem("(or (lit l1) (lit l2))"))
    assert caught.value.code == "goal_not_conjunctive"
    assert "give a problem whose goal is a conjunction of facts" in str(caught.value)


def test_an_object_fluent_is_a_typed_refusal_not_the_end_of_the_process() -> None:
    # Before: the translator's SystemExit, which ends the service that parses the text.
    fluent = LAMPS.format(extra="").replace(
        "(:action", "(:functions (owner ?l - lamp) - object)\n  (:action", 1)
    with pytest.raises(UnsupportedRequirementError) as caught:
        parse_domain(fluent)
    assert caught.value.requirements == (":object-fluents",)
    assert "object fluents" in str(caught.value) and "owner" in str(caught.value)


def test_an_initial_atom_stated_twice_parses_without_a_word_on_stderr(
        capfd: pytest.CaptureFixture[str]) -> None:
    """The translator's parser prints "Warning: ... specified twice" on stderr (it reached
    ``duplex bench``'s output once per such problem); ours logs it at debug level."""
    domain = "(define (domain d) (:predicates (p ?x)) (:action a :parameters (?x) " \
             ":precondition (p ?x) :effect (not (p ?x))))"
    problem = "(define (problem q) (:domain d) (:objects o) (:init (p o) (p o)) (:goal (not (p o))))"
    parsed = parse_task(domain, problem)
    assert len(parsed.problem.init) == 1
    captured = capfd.readouterr()
    assert "specified twice" not in captured.err + captured.out
