"""Root cause by back-chaining: the initial facts whose addition brings every goal atom within
delete-relaxed reach (``missing_initial_facts``), and the invariant groups' suggestions."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.benchmark.diagnosis import without_fact
from app.planning.diagnose import (
    diagnose_unsolved,
    find_root_cause,
    goal_relaxed_reachable,
)
from app.planning.diagnose.reachability import explore
from app.planning.model.diagnostics import Diagnostic
from app.planning.model.pddl import Atom, ParsedTask, parse_task

ROOT = Path(__file__).resolve().parents[3]
LLMP = ROOT.parent / "shared" / "bench" / "llmp"
BLOCKS_DOMAIN = (ROOT / "domains" / "blocksworld" / "domain.pddl").read_text()

pytestmark = pytest.mark.skipif(not LLMP.is_dir(), reason="benchmark data not present")


def _deleted(suite: str, problem: str, fact: str) -> ParsedTask:
    predicate, *args = fact.strip("()").split()
    domain = (LLMP / suite / "domain.pddl").read_text()
    text = without_fact((LLMP / suite / f"{problem}.pddl").read_text(), Atom(predicate, tuple(args)))
    task = parse_task(domain, text)
    assert Atom(predicate, tuple(args)) not in task.problem.init
    return task


def _by_code(found: tuple[Diagnostic, ...], code: str) -> Diagnostic:
    return next(d for d in found if d.code == code)


def _with(task: ParsedTask, facts: tuple[str, ...]) -> bool:
    atoms = [Atom(f.strip("()").split()[0], tuple(f.strip("()").split()[1:])) for f in facts]
    return explore(task, atoms).goal_reachable


def test_barman_names_the_missing_clean_shot_not_only_the_goal() -> None:
    task = _deleted("barman", "p01", "(clean shot2)")
    assert not goal_relaxed_reachable(task)
    found = diagnose_unsolved(task)
    assert _by_code(found, "goal_unreachable").subject == ("(contains shot2 cocktail3)",)
    root = _by_code(found, "missing_initial_facts")
    assert root.suggest == ("(clean shot2)",)
    assert root.to_json()["suggest"] == [{"add": "(clean shot2)"}]
    assert "add (clean shot2)" in root.message and "clean" in root.message
    assert _with(task, root.suggest)


def test_a_block_without_position_gets_one_fact_that_places_it() -> None:
    problem = """(define (problem stuck) (:domain blocksworld) (:objects a b)
      (:init (arm-empty) (on-table b) (clear b) (clear a)) (:goal (on a b)))"""
    task = parse_task(BLOCKS_DOMAIN, problem)
    cause = find_root_cause(task, explore(task))
    assert cause is not None and cause.sufficient
    assert cause.goals == (Atom("on", ("a", "b")),)
    # One fact; not the goal itself, which is the symptom.
    assert len(cause.add) == 1 and cause.add[0] != Atom("on", ("a", "b"))
    assert cause.add[0].args[0] == "a" and {"on", "holding"} <= set(cause.predicates())
    assert _with(task, tuple(str(a) for a in cause.add))


def test_one_deleted_fact_that_breaks_two_chains_is_found_as_one() -> None:
    # (on b1 b2) placed b1 and covered b2: no other single fact repairs both.
    task = _deleted("blocksworld", "p05", "(on b1 b2)")
    root = _by_code(diagnose_unsolved(task), "missing_initial_facts")
    assert root.suggest == ("(on b1 b2)",)


def test_an_empty_invariant_group_suggests_its_members() -> None:
    task = _deleted("blocksworld", "p04", "(arm-empty)")
    found = diagnose_unsolved(task)
    group = next(d for d in found if d.code == "invariant_violation" and d.suggest)
    assert group.suggest == ("(arm-empty)",) and "Suggestion: add (arm-empty)" in group.message
    assert _by_code(found, "missing_initial_facts").suggest == ("(arm-empty)",)


def test_a_deleted_static_fact_is_the_root() -> None:
    # (next l0 l1) is never added by any action: the leaf back-chaining looks for.
    task = _deleted("barman", "p01", "(next l0 l1)")
    root = _by_code(diagnose_unsolved(task), "missing_initial_facts")
    assert "(next l0 l1)" in root.suggest


def test_reachable_goals_have_no_root_cause() -> None:
    task = parse_task((LLMP / "barman" / "domain.pddl").read_text(),
                      (LLMP / "barman" / "p01.pddl").read_text())
    assert find_root_cause(task, explore(task)) is None
    assert all(d.code != "missing_initial_facts" for d in diagnose_unsolved(task))


def test_suggestions_survive_the_json_round_trip() -> None:
    task = _deleted("barman", "p01", "(clean shot2)")
    root = _by_code(diagnose_unsolved(task), "missing_initial_facts")
    assert Diagnostic.from_json(root.to_json()) == root
    plain = Diagnostic(3, "x", "y")
    assert "suggest" not in plain.to_json() and Diagnostic.from_json(plain.to_json()) == plain


def test_a_dispenser_left_out_is_suggested_not_a_new_recipe() -> None:
    # Changing cocktail2's recipe would also reach the goal; a second part2 for a cocktail that
    # has one breaks the pattern, a dispenser with nothing to dispense fills a gap.
    task = _deleted("barman", "p02", "(dispenses dispenser2 ingredient2)")
    found = diagnose_unsolved(task)
    assert _by_code(found, "missing_initial_facts").suggest == ("(dispenses dispenser2 ingredient2)",)
    stateless = _by_code(found, "object_without_state")
    assert stateless.subject == ("dispenser2",) and "(dispenses dispenser2 ?)" in stateless.message


@pytest.mark.parametrize("suite, problem, fact, pattern", [
    ("storage", "p04", "(connected loadarea depot48-2-1)", "(connected ?x ?y) with (connected ?y ?x)"),
    ("floortile", "p01", "(up tile_1-1 tile_0-1)", "(down ?x ?y) with (up ?y ?x)"),
])
def test_a_one_way_link_in_a_two_way_map_is_a_relation_gap(suite: str, problem: str, fact: str,
                                                            pattern: str) -> None:
    task = _deleted(suite, problem, fact)
    # Relaxed reachability sees nothing: the way there exists, the way back does not.
    assert goal_relaxed_reachable(task)
    gap = _by_code(diagnose_unsolved(task), "relation_gap")
    assert gap.suggest == (fact,) and pattern in gap.message and str(gap.severity) == "warning"


def test_a_complete_two_way_map_has_no_relation_gap() -> None:
    for suite in ("storage", "floortile"):
        task = parse_task((LLMP / suite / "domain.pddl").read_text(),
                          (LLMP / suite / "p01.pddl").read_text())
        assert all(d.code != "relation_gap" for d in diagnose_unsolved(task))
