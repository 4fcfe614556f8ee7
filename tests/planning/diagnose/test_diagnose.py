"""Level-3 diagnostics on benchmark problems made unsolvable by deleting initial facts."""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from app.planning.diagnose import (
    MAX_DIAGNOSTICS,
    diagnose_unsolved,
    invariant_groups,
    relaxed_reachable_atoms,
)
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.pddl import Atom, ParsedTask, parse_task

BENCH = Path(__file__).resolve().parents[4] / "shared" / "bench"
SUITES = ("llmp/blocksworld", "llmp/grippers", "llmp/storage", "visitall", "delta/pc")

pytestmark = pytest.mark.skipif(not BENCH.is_dir(), reason="benchmark data not present")

# Generous for a loaded 2-core machine; the benchmark problems take milliseconds.
MAX_SECONDS = 1.0


Edit = Callable[[str], str]


def _load(suite: str, problem: str, edit: Edit | None = None) -> ParsedTask:
    folder = BENCH / suite
    text = (folder / f"{problem}.pddl").read_text()
    if edit is not None:
        text = edit(text)
    return parse_task((folder / "domain.pddl").read_text(), text)


def _split(text: str) -> tuple[str, str]:
    """Split a problem text at its goal, so edits touch the initial state only."""
    at = text.index("(:goal")
    return text[:at], text[at:]


def _drop_init(pattern: str) -> Edit:
    """Return an edit that deletes every initial fact matching the regex ``pattern``."""

    def edit(text: str) -> str:
        head, goal = _split(text)
        cut, count = re.subn(pattern, "", head)
        assert count, f"no initial fact matches {pattern}"
        return cut + goal

    return edit


def _add_init(fact: str) -> Edit:
    def edit(text: str) -> str:
        head, goal = _split(text)
        at = head.index("(:init") + len("(:init")
        return head[:at] + f" {fact} " + head[at:] + goal

    return edit


def _by_code(found: tuple[Diagnostic, ...], code: str) -> list[Diagnostic]:
    return [d for d in found if d.code == code]


def _subjects(found: tuple[Diagnostic, ...], code: str) -> list[str]:
    return [s for d in _by_code(found, code) for s in d.subject]


def _problems() -> list[tuple[str, str]]:
    if not BENCH.is_dir():
        return []
    return [
        (suite, path.stem)
        for suite in SUITES
        for path in sorted((BENCH / suite).glob("p[0-9]*.pddl"))
    ]


@pytest.mark.parametrize(("suite", "problem"), _problems())
def test_ground_truths_have_no_errors_and_are_fast(suite: str, problem: str) -> None:
    task = _load(suite, problem)
    start = time.perf_counter()
    found = diagnose_unsolved(task)
    elapsed = time.perf_counter() - start
    assert elapsed < MAX_SECONDS
    assert [d for d in found if d.severity is Severity.ERROR] == []
    assert all(d.level == 3 for d in found)
    reachable = relaxed_reachable_atoms(task)
    goal = task.problem.goal or ()
    assert all(lit.atom in reachable for lit in goal if not lit.negated)
    init = set(task.problem.init)
    if not all(lit.atom in init for lit in goal):
        assert _by_code(found, "goal_relaxed_reachable")


def test_relaxed_reachability_grows_from_the_initial_state() -> None:
    task = _load("llmp/blocksworld", "p03")
    reachable = relaxed_reachable_atoms(task)
    assert set(task.problem.init) < reachable
    assert all(lit.atom in reachable for lit in task.problem.goal or ())
    # Without the free hand no action can fire: nothing beyond the initial state is reachable.
    stuck = _load("llmp/blocksworld", "p03", _drop_init(r"\(arm-empty\)"))
    assert relaxed_reachable_atoms(stuck) == set(stuck.problem.init)


def test_blocksworld_without_free_hand() -> None:
    task = _load("llmp/blocksworld", "p03", _drop_init(r"\(arm-empty\)"))
    found = diagnose_unsolved(task)
    unreachable = _subjects(found, "goal_unreachable")
    assert sorted(unreachable) == sorted(str(lit) for lit in task.problem.goal or ())
    blockers = _subjects(found, "action_never_applicable")
    assert "(arm-empty)" in blockers
    assert {d.message.split()[1] for d in _by_code(found, "action_never_applicable")} == set(
        task.domain.actions
    )
    assert "(arm-empty)" in _subjects(found, "invariant_violation")


def test_blocksworld_block_without_position() -> None:
    task = _load("llmp/blocksworld", "p03", _drop_init(r"\(on-table b2\)"))
    found = diagnose_unsolved(task)
    violations = _by_code(found, "invariant_violation")
    assert any("b2" in d.subject and "on-table" in d.message for d in violations)
    # b2 must end up on b1: the goal is provably out of reach, so the violation is an error.
    blocking = [d for d in violations if "b2" in d.subject]
    assert blocking[0].severity is Severity.ERROR
    assert "(on b2 b1)" in _subjects(found, "goal_unreachable")


def test_blocksworld_block_in_two_places() -> None:
    task = _load("llmp/blocksworld", "p03", _add_init("(on b4 b1)"))
    found = diagnose_unsolved(task)
    crowded = [d for d in _by_code(found, "invariant_violation") if "(on-table b4)" in d.subject]
    assert crowded and "(on b4 b1)" in crowded[0].subject
    assert crowded[0].severity is Severity.WARNING


def test_grippers_robots_without_position() -> None:
    task = _load("llmp/grippers", "p03", _drop_init(r"\(at-robby [^)]*\)"))
    found = diagnose_unsolved(task)
    robots = sorted(n for n, t in task.problem.objects.items() if t == "robot")
    assert any(
        sorted(d.subject) == robots and "at-robby" in d.message
        for d in _by_code(found, "invariant_violation")
    )
    assert any("at-robby" in s for s in _subjects(found, "action_never_applicable"))
    assert _subjects(found, "goal_unreachable")


def test_visitall_cut_off_cell() -> None:
    base = _load("visitall", "p03")
    init = set(base.problem.init)
    targets = [lit.atom.args[0] for lit in base.problem.goal or () if lit.atom not in init]
    cell = targets[0]
    task = _load("visitall", "p03", _drop_init(rf"\(connected [^)]*\b{cell}\b[^)]*\)"))
    found = diagnose_unsolved(task)
    unreachable = _subjects(found, "goal_unreachable")
    assert f"(visited {cell})" in unreachable
    reachable = relaxed_reachable_atoms(task)
    assert all(Atom("visited", (s[len("(visited ") : -1],)) not in reachable for s in unreachable)
    assert cell in _subjects(found, "object_without_state")


def test_visitall_without_any_connection() -> None:
    task = _load("visitall", "p03", _drop_init(r"\(connected [^)]*\)"))
    found = diagnose_unsolved(task)
    assert "(connected ?curpos ?nextpos)" in _subjects(found, "action_never_applicable")


def test_pc_item_not_pickable() -> None:
    task = _load("delta/pc", "p01", _drop_init(r"\(item_pickable psu\)"))
    found = diagnose_unsolved(task)
    assert "(item_at psu living_room)" in _subjects(found, "goal_unreachable")
    # Only the assembly needs every part at once; the psu's class and pickability clash.
    never = _by_code(found, "action_never_applicable")
    assert [d.message.split()[1] for d in never] == ["assemble"]
    assert any("item_pickable" in s for s in never[0].subject)
    assert any("item_is_psu" in s for s in never[0].subject)


def test_pc_item_without_position() -> None:
    task = _load("delta/pc", "p01", _drop_init(r"\(item_at psu [^)]*\)"))
    found = diagnose_unsolved(task)
    violations = [d for d in _by_code(found, "invariant_violation") if "psu" in d.subject]
    assert violations and violations[0].severity is Severity.ERROR
    assert "item_at" in violations[0].message


def test_storage_hoist_without_position() -> None:
    task = _load("llmp/storage", "p03", _drop_init(r"\(at hoist0 [^)]*\)"))
    found = diagnose_unsolved(task)
    assert any(
        d.subject == ("hoist0",) and "(at ?o ?any)" in d.message
        for d in _by_code(found, "invariant_violation")
    )
    assert "(in crate0 depot48)" in _subjects(found, "goal_unreachable")


def test_negated_static_goal_is_unreachable() -> None:
    base = _load("visitall", "p03")
    fact = next(a for a in base.problem.init if a.predicate == "connected")

    def edit(text: str) -> str:
        return text.replace("(:goal\n(and", f"(:goal\n(and (not {fact})", 1)

    found = diagnose_unsolved(_load("visitall", "p03", edit))
    assert _subjects(found, "goal_unreachable") == [f"(not {fact})"]


def test_goal_already_true_and_no_goal() -> None:
    done = diagnose_unsolved(_load("llmp/blocksworld", "p01"))
    assert [d.severity for d in _by_code(done, "goal_already_true")] == [Severity.INFO]
    assert not _by_code(done, "goal_relaxed_reachable")

    def no_goal(text: str) -> str:
        head, _goal = _split(text)
        return head + "(:goal (and)))"

    empty = diagnose_unsolved(_load("llmp/blocksworld", "p03", no_goal))
    assert [d.severity for d in _by_code(empty, "no_goal")] == [Severity.ERROR]


def test_undeclared_type_and_type_mismatch() -> None:
    def retype(text: str) -> str:
        return text.replace("ball1 ball2 - object", "ball1 ball2 - ball")

    found = diagnose_unsolved(_load("llmp/grippers", "p01", retype))
    assert sorted(_subjects(found, "undeclared")) == ["ball1", "ball2"]
    assert not _by_code(found, "analysis_failed")

    def misplace(text: str) -> str:
        head, goal = _split(text)
        return head.replace("(at ball1 room1)", "(at ball1 robot1)") + goal

    mismatched = diagnose_unsolved(_load("llmp/grippers", "p01", misplace))
    assert _subjects(mismatched, "type_mismatch") == ["(at ball1 robot1)"]


def test_subject_lists_are_capped() -> None:
    task = _load("visitall", "p03", _drop_init(r"\(connected [^)]*\)"))
    full = _by_code(diagnose_unsolved(task, limit=100), "goal_unreachable")[0]
    short = _by_code(diagnose_unsolved(task, limit=2), "goal_unreachable")[0]
    assert len(full.subject) > 2
    assert short.subject == full.subject[:2]
    assert f"(and {len(full.subject) - 2} more)" in short.message
    with pytest.raises(ValueError):
        diagnose_unsolved(task, limit=0)


# Many actions, each needing a fact that is never true: more findings than fit.
MANY = "(define (domain many) (:requirements :strips) (:predicates (done) {preds}) {actions})"
ACTION = "(:action a{i} :parameters () :precondition (p{i}) :effect (done))"


def test_number_of_diagnostics_is_capped() -> None:
    count = MAX_DIAGNOSTICS + 5
    domain = MANY.format(
        preds=" ".join(f"(p{i})" for i in range(count)),
        actions=" ".join(ACTION.format(i=i) for i in range(count)),
    )
    task = parse_task(domain, "(define (problem q) (:domain many) (:init) (:goal (done)))")
    found = diagnose_unsolved(task)
    assert len(found) == MAX_DIAGNOSTICS
    assert found[0].code == "goal_unreachable"
    assert found[-1].code == "more_diagnostics"
    shown = len(_by_code(found, "action_never_applicable"))
    assert f"{count - shown} further" in found[-1].message


LAMPS = """(define (domain lamps)
  (:requirements :strips :typing :derived-predicates :disjunctive-preconditions
                 :existential-preconditions :conditional-effects)
  (:types lamp switch)
  (:predicates (lit ?l - lamp) (wired ?s - switch ?l - lamp) (pressed ?s - switch) (bright))
  (:derived (bright) (exists (?l - lamp) (lit ?l)))
  (:action press
    :parameters (?s - switch)
    :precondition (or (exists (?l - lamp) (wired ?s ?l)) (pressed ?s))
    :effect (and (pressed ?s) (forall (?l - lamp) (when (wired ?s ?l) (lit ?l))))))
"""
LAMPS_PROBLEM = """(define (problem two) (:domain lamps) (:objects l1 l2 - lamp s1 - switch)
  (:init (wired s1 l1) {init}) (:goal (and (lit l1) (lit l2))))"""


def test_translator_task_is_left_unchanged() -> None:
    task = parse_task(LAMPS, LAMPS_PROBLEM.format(init=""))

    def shape() -> list[tuple[str, str, int]]:
        return [(a.name, str(a.precondition), len(a.effects)) for a in task.fd_task.actions]

    before = shape()
    first = diagnose_unsolved(task)
    assert shape() == before
    assert diagnose_unsolved(task) == first
    assert _subjects(first, "goal_unreachable") == ["(lit l2)"]


def test_translator_failure_degrades_to_a_warning() -> None:
    # A derived predicate stated as an initial fact makes the translator exit.
    task = parse_task(LAMPS, LAMPS_PROBLEM.format(init="(bright)"))
    found = diagnose_unsolved(task)
    failed = _by_code(found, "analysis_failed")
    assert failed and failed[0].severity is Severity.WARNING
    assert "l2" in _subjects(found, "object_without_state")


def test_invariant_groups_are_mutex_groups() -> None:
    task = _load("llmp/blocksworld", "p03")
    groups = invariant_groups(task)
    reachable = {str(a) for a in relaxed_reachable_atoms(task)}
    init = {str(a) for a in task.problem.init}
    assert groups
    for group in groups:
        assert len(group) > 1 and set(group) <= reachable
        assert sum(1 for atom in group if atom in init) == 1
    assert any("(arm-empty)" in g and "(holding b1)" in g for g in groups)
