"""The plan validator: real Fast Downward plans on every benchmark suite, mutations of them,
hand-made cases with a known answer, small hand-written ADL domains, and plan-text parsing."""

from __future__ import annotations

import importlib.util
import json
import os
import random
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import pytest

from app.planning.model.errors import PDDLParseError, PlanSyntaxError
from app.planning.model.pddl import ParsedTask, parse_task
from app.planning.validate.validator import (
    Execution,
    PlanStep,
    State,
    ValidationResult,
    execute_plan,
    parse_plan,
    validate_plan,
    validate_texts,
)

BENCH = Path(__file__).resolve().parents[4] / "shared" / "bench"
# Fast Downward's own limit counts CPU time; ours is wall-clock, for a loaded machine.
FD_CPU_LIMIT_S = 10
FD_WALL_LIMIT_S = 20
# Positions sampled per mutation kind and plan: enough to hit every action kind, cheap enough.
MUTATIONS_PER_KIND = 6


# --- benchmark cases and their Fast Downward plans --------------------------------------------


@dataclass(frozen=True)
class Case:
    id: str
    domain: Path
    problem: Path
    meta: Path | None = None


def _cases() -> list[Case]:
    cases: list[Case] = []
    for name in ("barman", "blocksworld", "floortile", "grippers", "storage", "termes"):
        for p in ("p01", "p02"):
            folder = BENCH / "llmp" / name
            cases.append(Case(f"{name}-{p}", folder / "domain.pddl", folder / f"{p}.pddl"))
    tyre = BENCH / "llmp" / "tyreworld"
    for p in ("p01", "p02"):
        cases.append(
            Case(
                f"tyreworld-{p}",
                tyre / "domain_constants.pddl",
                tyre / "gt_without_constants" / f"{p}.pddl",
            )
        )
    for p in ("p01", "p02"):
        cases.append(
            Case(f"visitall-{p}", BENCH / "visitall/domain.pddl", BENCH / f"visitall/{p}.pddl")
        )
    for name in ("pc", "clean", "dining", "office"):
        folder = BENCH / "delta" / name
        for p in ("p01", "p02"):
            cases.append(
                Case(
                    f"{name}-{p}",
                    folder / "domain.pddl",
                    folder / f"{p}.pddl",
                    folder / f"{p}.meta.json",
                )
            )
    return cases


CASES = _cases() if BENCH.is_dir() else []
needs_bench = pytest.mark.skipif(not BENCH.is_dir(), reason=f"benchmark data not at {BENCH}")


def _fd_driver() -> Path:
    spec = importlib.util.find_spec("up_fast_downward")
    assert spec is not None and spec.submodule_search_locations
    return Path(next(iter(spec.submodule_search_locations))) / "downward" / "fast-downward.py"


@dataclass(frozen=True)
class FdPlan:
    text: str
    cost: int
    """The cost Fast Downward states in the plan file's last line."""


_COST_LINE = re.compile(r"^; cost = (\d+) \((unit|general) cost\)", re.MULTILINE)


def run_fast_downward(domain: Path, problem: Path, workdir: Path) -> FdPlan | None:
    """Solve with lama-first; return the plan, or None when not solved within the limits."""
    workdir.mkdir(parents=True, exist_ok=True)
    plan_file = workdir / "sas_plan"
    command = [
        sys.executable,
        str(_fd_driver()),
        "--overall-time-limit",
        f"{FD_CPU_LIMIT_S}s",
        "--alias",
        "lama-first",
        "--plan-file",
        str(plan_file),
        str(domain),
        str(problem),
    ]
    # Own process group: killing the driver alone would orphan the search process.
    process = subprocess.Popen(
        command,
        cwd=workdir,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        code = process.wait(timeout=FD_WALL_LIMIT_S)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
        return None
    if code != 0 or not plan_file.exists():
        return None
    text = plan_file.read_text()
    match = _COST_LINE.search(text)
    assert match, f"no cost line in {plan_file}"
    return FdPlan(text, int(match.group(1)))


@pytest.fixture(scope="session")
def fd_plans(tmp_path_factory: pytest.TempPathFactory) -> dict[str, FdPlan | None]:
    """Every case's Fast Downward plan, solved once per session, two at a time."""
    root = tmp_path_factory.mktemp("fd")
    with ThreadPoolExecutor(max_workers=2) as pool:
        plans = pool.map(lambda c: run_fast_downward(c.domain, c.problem, root / c.id), CASES)
        return dict(zip((c.id for c in CASES), plans, strict=True))


def _task(case: Case) -> ParsedTask:
    return parse_task(case.domain.read_text(), case.problem.read_text())


def _plan_for(case: Case, fd_plans: dict[str, FdPlan | None]) -> FdPlan:
    plan = fd_plans[case.id]
    if plan is None:
        if case.id.startswith("floortile"):
            pytest.skip(f"{case.id}: ground truth not solved within {FD_CPU_LIMIT_S} s")
        pytest.fail(f"Fast Downward did not solve {case.id}")
    return plan


def _gt_cost(case: Case) -> int | None:
    if case.meta is None:
        return None
    return int(json.loads(case.meta.read_text())["gt_cost"])


# --- independent checks of what the validator reports -----------------------------------------

_POSITIVE = re.compile(r"^\(([^\s()]+)((?: [^\s()]+)*)\)$")
_NEGATIVE = re.compile(r"^\(not \(([^\s()]+)((?: [^\s()]+)*)\)\)$")


def _literal_holds(text: str, state: State) -> bool | None:
    """Decide a rendered ground literal in ``state``; None for anything richer than a literal."""
    for pattern, negated in ((_NEGATIVE, True), (_POSITIVE, False)):
        match = pattern.match(text)
        if match:
            predicate, args = match.group(1), tuple(match.group(2).split())
            true = args[0] == args[1] if predicate == "=" else (predicate, *args) in state
            return true != negated
    return None


def _unmet_goal_literals(task: ParsedTask, state: State) -> set[str]:
    """The goal literals false in ``state``, from the problem model, not the validator."""
    assert task.problem.goal is not None, "benchmark goals are conjunctions of literals"
    return {
        str(g)
        for g in task.problem.goal
        if ((g.atom.predicate, *g.atom.args) in state) == g.negated
    }


def assert_consistent(task: ParsedTask, steps: Sequence[PlanStep], gt_cost: int | None) -> None:
    """Check a verdict against facts derived without trusting it.

    Accepted: the goal holds in the reported final state, and the plan is no shorter than the
    known optimum. Rejected at step k: the first k-1 steps apply and end in the state reported,
    and each unsatisfied literal is indeed false there. Goal unmet: exactly the false goals.
    """
    execution = execute_plan(task, steps)
    result, state = execution.result, execution.final_state
    assert result.steps == len(steps)
    if result.valid:
        assert not _unmet_goal_literals(task, state)
        assert result.cost == len(steps) or task.domain.has_action_costs
        if gt_cost is not None:
            assert len(steps) >= gt_cost, "accepted a plan shorter than the proven optimum"
        return
    if result.failed_step is None:
        assert set(result.unmet_goals) == _unmet_goal_literals(task, state) != set()
        assert result.unsatisfied == ()
        return
    k = result.failed_step
    prefix = execute_plan(task, steps[: k - 1])
    assert prefix.result.failed_step is None
    assert prefix.final_state == state
    for literal in result.unsatisfied:
        assert _literal_holds(literal, state) is not True, literal
    assert result.cost is None and result.unmet_goals == ()


# --- mutations ---------------------------------------------------------------------------------


def _objects(task: ParsedTask) -> dict[str, str]:
    return {**task.domain.constants, **task.problem.objects}


def _positions(rng: random.Random, length: int) -> list[int]:
    return sorted(rng.sample(range(length), min(length, MUTATIONS_PER_KIND)))


def _maybe_valid_mutations(
    task: ParsedTask, steps: tuple[PlanStep, ...], rng: random.Random
) -> Iterator[tuple[str, tuple[PlanStep, ...]]]:
    """Mutations that may or may not leave the plan valid."""
    for i in _positions(rng, len(steps)):
        yield f"drop {i + 1}", steps[:i] + steps[i + 1 :]
        yield f"duplicate {i + 1}", steps[: i + 1] + steps[i:]
    for i in _positions(rng, len(steps) - 1):
        yield f"swap {i + 1}", (*steps[:i], steps[i + 1], steps[i], *steps[i + 2 :])
    objects = _objects(task)
    for i in _positions(rng, len(steps)):
        step = steps[i]
        if not step.args:
            continue
        j = rng.randrange(len(step.args))
        same_type = sorted(
            o for o, t in objects.items() if t == objects[step.args[j]] and o != step.args[j]
        )
        if same_type:
            args = list(step.args)
            args[j] = rng.choice(same_type)
            mutated = _with_step(steps, i, replace(step, args=tuple(args)))
            yield f"same-type argument {i + 1}", mutated


def _with_step(steps: tuple[PlanStep, ...], i: int, step: PlanStep) -> tuple[PlanStep, ...]:
    return (*steps[:i], step, *steps[i + 1 :])


def _invalid_mutations(
    task: ParsedTask, steps: tuple[PlanStep, ...], rng: random.Random
) -> Iterator[tuple[str, int, tuple[PlanStep, ...]]]:
    """Mutations that break step i for certain, with that step's 0-based index."""
    objects = _objects(task)
    for i in _positions(rng, len(steps)):
        step = steps[i]
        yield "unknown action", i, _with_step(steps, i, replace(step, name=step.name + "-x"))
        yield "extra argument", i, _with_step(steps, i, replace(step, args=(*step.args, "b1")))
        if step.args:
            unknown = replace(step, args=("no-such-thing",) * len(step.args))
            yield "unknown object", i, _with_step(steps, i, unknown)
            yield "missing argument", i, _with_step(steps, i, replace(step, args=step.args[:-1]))
            signature = task.domain.actions[step.name]
            j = rng.randrange(len(step.args))
            allowed = signature.parameters[j][1]
            wrong = sorted(o for o, t in objects.items() if not task.domain.is_subtype(t, allowed))
            if wrong:
                args = list(step.args)
                args[j] = rng.choice(wrong)
                yield "wrong type", i, _with_step(steps, i, replace(step, args=tuple(args)))


# --- benchmark tests ---------------------------------------------------------------------------


@needs_bench
@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_fast_downward_plan_is_valid_with_its_cost(
    case: Case, fd_plans: dict[str, FdPlan | None]
) -> None:
    plan = _plan_for(case, fd_plans)
    task = _task(case)
    result = validate_plan(task, plan.text)
    assert result == ValidationResult(True, None, "", (), (), plan.cost, len(parse_plan(plan.text)))
    gt_cost = _gt_cost(case)
    if gt_cost is not None:
        assert result.steps >= gt_cost
    assert_consistent(task, parse_plan(plan.text), gt_cost)


@needs_bench
@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_mutated_plans_are_rejected_exactly_when_invalid(
    case: Case, fd_plans: dict[str, FdPlan | None]
) -> None:
    steps = parse_plan(_plan_for(case, fd_plans).text)
    if not steps:
        pytest.skip(f"{case.id}: the goal holds initially; the plan is empty")
    task = _task(case)
    rng = random.Random(case.id)
    gt_cost = _gt_cost(case)
    for _label, mutated in _maybe_valid_mutations(task, steps, rng):
        assert_consistent(task, mutated, gt_cost)
    if gt_cost == len(steps):
        # An optimal plan has no step to spare: dropping any one must break it.
        for i in range(len(steps)):
            assert not validate_plan(task, steps[:i] + steps[i + 1 :]).valid
    for label, i, mutated in _invalid_mutations(task, steps, rng):
        result = validate_plan(task, mutated)
        assert (result.valid, result.failed_step, result.unsatisfied) == (False, i + 1, ()), label
        assert result.reason.startswith(f"Step {i + 1} {mutated[i]}"), result.reason


_SOL_PATTERNS = {
    # The shipped examples are English sentences; these rewrite them into the domain's actions.
    "blocksworld": [
        (r"unstack (\w+) from (\w+)", r"(unstack \1 \2)"),
        (r"stack (\w+) on (\w+)", r"(stack \1 \2)"),
        (r"pickup (\w+)", r"(pickup \1)"),
        (r"putdown (\w+)", r"(putdown \1)"),
    ],
    "grippers": [
        (
            r"robot(\d) picks up (\w+) with its (l|r)\w* gripper in (\w+)",
            r"(pick robot\1 \2 \4 \3gripper\1)",
        ),
        (
            r"robot(\d) drops (\w+) in (\w+) with its (l|r)\w* gripper",
            r"(drop robot\1 \2 \3 \4gripper\1)",
        ),
        (r"robot(\d) moves from (\w+) to (\w+)", r"(move robot\1 \2 \3)"),
    ],
}


def _sol_to_plan(domain: str, text: str) -> list[str]:
    steps: list[str] = []
    for sentence in re.split(r"[,.]\s*\n?", text.lower()):
        sentence = sentence.strip()
        if not sentence:
            continue
        for pattern, template in _SOL_PATTERNS[domain]:
            if re.fullmatch(pattern, sentence):
                steps.append(re.sub(pattern, template, sentence))
                break
        else:
            raise AssertionError(f"unrecognised sentence {sentence!r}")
    return steps


@needs_bench
@pytest.mark.parametrize("domain", sorted(_SOL_PATTERNS))
def test_shipped_example_solutions_are_valid(domain: str) -> None:
    folder = BENCH / "llmp" / domain
    text = (folder / "p_example.sol").read_text()
    with pytest.raises(PlanSyntaxError, match="line 1"):
        parse_plan(text)  # English, not a plan
    steps = _sol_to_plan(domain, text)
    result = validate_texts(
        (folder / "domain.pddl").read_text(), (folder / "p_example.pddl").read_text(), steps
    )
    assert result.valid, result.reason
    assert result.cost == result.steps == len(steps)


# --- hand-made blocksworld cases with a known answer -------------------------------------------


@pytest.fixture(scope="module")
def blocks() -> ParsedTask:
    if not BENCH.is_dir():
        pytest.skip(f"benchmark data not at {BENCH}")
    folder = BENCH / "llmp" / "blocksworld"
    return parse_task((folder / "domain.pddl").read_text(), (folder / "p_example.pddl").read_text())


def test_tasks_of_one_domain_share_nothing_that_grows() -> None:
    # The parsed domain is cached per text; each task still has lists of its own, so what
    # one task's analysis adds (the translator's normalisation appends axioms) stays there.
    folder = BENCH / "llmp" / "blocksworld"
    if not folder.is_dir():
        pytest.skip(f"benchmark data not at {BENCH}")
    domain = (folder / "domain.pddl").read_text()
    first = parse_task(domain, (folder / "p01.pddl").read_text())
    second = parse_task(domain, (folder / "p02.pddl").read_text())
    assert first.domain is second.domain  # parsed once
    first.fd_task.add_axiom([], first.fd_task.goal)
    first.fd_task.actions.pop()
    assert len(second.fd_task.axioms) == 0 and len(second.fd_task.actions) == 4
    third = parse_task(domain, (folder / "p01.pddl").read_text())
    assert len(third.fd_task.predicates) == len(second.fd_task.predicates)
    assert {o.name for o in third.fd_task.objects} == {o.name for o in first.fd_task.objects}


# Initially b3 on b2 on b5 on b1 on b4 (on the table); the goal is (on b4 b3).
BLOCKS_PLAN = [
    "(unstack b3 b2)",
    "(putdown b3)",
    "(unstack b2 b5)",
    "(putdown b2)",
    "(unstack b5 b1)",
    "(putdown b5)",
    "(unstack b1 b4)",
    "(putdown b1)",
    "(pickup b4)",
    "(stack b4 b3)",
]


def test_picking_up_a_covered_block_fails_at_that_step(blocks: ParsedTask) -> None:
    result = validate_plan(blocks, ["(pickup b4)"])
    assert (result.valid, result.failed_step, result.unsatisfied) == (False, 1, ("(clear b4)",))
    assert "(clear b4)" in result.reason and result.cost is None

    result = validate_plan(blocks, [*BLOCKS_PLAN[:2], "(pickup b5)"])
    assert result.failed_step == 3
    assert result.unsatisfied == ("(clear b5)", "(on-table b5)")


def test_a_plan_one_step_short_reports_the_unmet_goal(blocks: ParsedTask) -> None:
    assert validate_plan(blocks, BLOCKS_PLAN) == ValidationResult(True, None, "", (), (), 10, 10)
    result = validate_plan(blocks, BLOCKS_PLAN[:-1])
    assert (result.valid, result.failed_step) == (False, None)
    assert result.unmet_goals == ("(on b4 b3)",)
    assert result.cost == result.steps == 9
    assert "(on b4 b3)" in result.reason


def test_a_duplicated_step_fails_on_what_the_first_copy_used_up(blocks: ParsedTask) -> None:
    result = validate_plan(blocks, [BLOCKS_PLAN[0], BLOCKS_PLAN[1], BLOCKS_PLAN[1]])
    assert (result.failed_step, result.unsatisfied) == (3, ("(holding b3)",))


def test_the_empty_plan(blocks: ParsedTask) -> None:
    result = validate_plan(blocks, "")
    assert (result.valid, result.failed_step, result.steps, result.cost) == (False, None, 0, 0)
    assert result.unmet_goals == ("(on b4 b3)",)


def test_result_json_shape(blocks: ParsedTask) -> None:
    assert validate_plan(blocks, ["pickup b4"]).to_json() == {
        "valid": False,
        "failed_step": 1,
        "reason": "Step 1 (pickup b4) cannot be applied because its precondition is not "
        "satisfied: (clear b4) must hold before it.",
        "unsatisfied": ["(clear b4)"],
        "unmet_goals": [],
        "cost": None,
        "steps": 1,
    }


def test_a_long_plan_validates_fast(blocks: ParsedTask) -> None:
    steps = BLOCKS_PLAN + ["(unstack b4 b3)", "(stack b4 b3)"] * 200
    start = time.perf_counter()
    result = validate_plan(blocks, steps)
    elapsed = time.perf_counter() - start
    assert result.valid and result.steps == 410
    assert elapsed < 0.5, f"{elapsed:.3f} s for 410 steps"


# --- hand-written domains for the ADL features -------------------------------------------------

LAMPS_DOMAIN = """
(define (domain lamps)
  (:requirements :typing :conditional-effects :negative-preconditions :equality)
  (:types lamp room)
  (:predicates (in ?l - lamp ?r - room) (lit ?l - lamp) (at ?r - room) (fresh) (seen ?r - room))
  ; Every lamp in the room flips: both whens read the state before the step.
  (:action flip-all
    :parameters (?r - room)
    :precondition (at ?r)
    :effect (forall (?l - lamp)
              (and (when (and (in ?l ?r) (lit ?l)) (not (lit ?l)))
                   (when (and (in ?l ?r) (not (lit ?l))) (lit ?l)))))
  ; Deletes (fresh) when it holds and adds it always: deletes go first, so it stays.
  (:action refresh
    :parameters (?r - room)
    :precondition (and (at ?r) (not (seen ?r)))
    :effect (and (when (fresh) (not (fresh))) (fresh) (seen ?r)))
  (:action walk
    :parameters (?from ?to - room)
    :precondition (and (at ?from) (not (= ?from ?to)))
    :effect (and (not (at ?from)) (at ?to))))
"""

LAMPS_PROBLEM = """
(define (problem two-rooms)
  (:domain lamps)
  (:objects l1 l2 l3 - lamp r1 r2 - room)
  (:init (at r1) (in l1 r1) (in l2 r1) (in l3 r2) (lit l1) (lit l3) (fresh))
  (:goal (and (not (lit l1)) (lit l2) (lit l3) (fresh))))
"""


def test_conditional_forall_effects_read_the_state_before_the_step() -> None:
    result = validate_texts(LAMPS_DOMAIN, LAMPS_PROBLEM, ["flip-all r1"])
    assert result.valid, result.reason
    twice = validate_texts(LAMPS_DOMAIN, LAMPS_PROBLEM, ["flip-all r1", "flip-all r1"])
    assert (twice.valid, twice.failed_step) == (False, None)
    assert twice.unmet_goals == ("(not (lit l1))", "(lit l2)")


def test_an_atom_deleted_and_added_in_one_step_stays_true() -> None:
    result = validate_texts(LAMPS_DOMAIN, LAMPS_PROBLEM, ["(refresh r1)", "(flip-all r1)"])
    assert result.valid, result.reason


def test_negative_preconditions_and_equality() -> None:
    again = validate_texts(LAMPS_DOMAIN, LAMPS_PROBLEM, ["(refresh r1)", "(refresh r1)"])
    assert (again.failed_step, again.unsatisfied) == (2, ("(not (seen r1))",))
    same = validate_texts(LAMPS_DOMAIN, LAMPS_PROBLEM, ["(walk r1 r1)"])
    assert (same.failed_step, same.unsatisfied) == (1, ("(not (= r1 r1))",))
    away = validate_texts(LAMPS_DOMAIN, LAMPS_PROBLEM, ["(walk r1 r2)", "(flip-all r1)"])
    assert (away.failed_step, away.unsatisfied) == (2, ("(at r1)",))


HOUSE_DOMAIN = """
(define (domain house)
  (:requirements :typing :adl)
  (:types door key vehicle - object car - vehicle)
  (:constants master - key)
  (:predicates (closed ?d - door) (has ?k - key) (armed) (alarm) (outside) (inside)
               (ready ?v - vehicle))
  (:action leave
    :parameters ()
    :precondition (forall (?d - door) (closed ?d))
    :effect (outside))
  (:action enter
    :parameters ()
    :precondition (exists (?k - key) (has ?k))
    :effect (inside))
  (:action ring
    :parameters ()
    :precondition (or (armed) (alarm))
    :effect (not (armed)))
  (:action disarm
    :parameters ()
    :precondition (imply (armed) (has master))
    :effect (not (armed)))
  (:action start
    :parameters (?v - vehicle ?k - key)
    :precondition (has ?k)
    :effect (ready ?v)))
"""

HOUSE_PROBLEM = """
(define (problem evening)
  (:domain house)
  (:objects front back - door spare - key c1 - car)
  (:init (closed front) (armed))
  (:goal (and (outside) (ready c1))))
"""


def _house(plan: list[str], init: str = "(closed front) (armed)") -> ValidationResult:
    problem = HOUSE_PROBLEM.replace("(closed front) (armed)", init)
    return validate_texts(HOUSE_DOMAIN, problem, plan)


def test_quantified_disjunctive_and_implied_preconditions() -> None:
    leave = _house(["(leave)"])
    assert (leave.failed_step, leave.unsatisfied) == (1, ("(closed back)",))
    assert _house(["(leave)"], "(closed front) (closed back)").unmet_goals == ("(ready c1)",)

    enter = _house(["(enter)"])
    assert enter.unsatisfied == ("(exists (?k - key) (has ?k))",)
    assert _house(["(enter)"], "(has spare)").failed_step is None

    assert _house(["(ring)", "(ring)"]).unsatisfied == ("(or (armed) (alarm))",)
    # The translator keeps imply as (or (not a) b).
    assert _house(["(disarm)"]).unsatisfied == ("(or (not (armed)) (has master))",)
    assert _house(["(disarm)"], "(armed) (has master)").failed_step is None


def test_supertypes_constants_and_wrong_types() -> None:
    everything = "(closed front) (closed back) (has master)"
    result = _house(["(start c1 master)", "(leave)"], everything)
    assert result.valid, result.reason  # a car is a vehicle; master is a domain constant
    wrong = _house(["(start master c1)"], everything)
    assert (wrong.failed_step, wrong.unsatisfied) == (1, ())
    assert "master" in wrong.reason and "vehicle" in wrong.reason
    unknown = _house(["(start c2 master)"], everything)
    assert unknown.failed_step == 1 and "c2" in unknown.reason


ROADS_DOMAIN = """
(define (domain roads)
  (:requirements :typing :action-costs)
  (:types city)
  (:predicates (at ?c - city) (road ?a ?b - city) (fueled))
  (:functions (road-length ?a ?b - city) (total-cost))
  (:action drive
    :parameters (?a ?b - city)
    :precondition (and (at ?a) (road ?a ?b))
    :effect (and (not (at ?a)) (at ?b) (increase (total-cost) (road-length ?a ?b))))
  (:action refuel
    :parameters (?c - city)
    :precondition (at ?c)
    :effect (and (fueled) (increase (total-cost) 2)))
  (:action wait
    :parameters ()
    :precondition ()
    :effect (and (increase (total-cost) 5))))
"""

ROADS_PROBLEM = """
(define (problem trip)
  (:domain roads)
  (:objects a b c d - city)
  (:init (at a) (road a b) (road b c) (road a c) (road c d)
         (= (road-length a b) 7) (= (road-length b c) 4) (= (road-length a c) 20)
         (= (total-cost) 0))
  (:goal (at c))
  (:metric minimize (total-cost)))
"""


def test_action_costs_with_constants_and_function_terms() -> None:
    result = validate_texts(
        ROADS_DOMAIN, ROADS_PROBLEM, ["(drive a b)", "(refuel b)", "(wait)", "(drive b c)"]
    )
    assert (result.valid, result.cost, result.steps) == (True, 18, 4)
    undefined = validate_texts(ROADS_DOMAIN, ROADS_PROBLEM, ["(drive a c)", "(drive c d)"])
    assert (undefined.valid, undefined.failed_step) == (False, 2)
    assert "(road-length c d)" in undefined.reason


def test_cost_agrees_with_fast_downward(tmp_path: Path) -> None:
    (tmp_path / "domain.pddl").write_text(ROADS_DOMAIN)
    (tmp_path / "problem.pddl").write_text(ROADS_PROBLEM)
    plan = run_fast_downward(tmp_path / "domain.pddl", tmp_path / "problem.pddl", tmp_path / "fd")
    assert plan is not None
    result = validate_texts(ROADS_DOMAIN, ROADS_PROBLEM, plan.text)
    assert (result.valid, result.cost) == (True, plan.cost)


def test_validate_texts_propagates_parse_errors() -> None:
    with pytest.raises(PDDLParseError):
        validate_texts(ROADS_DOMAIN.replace("(at ?b)", "(at ?b ?a)"), ROADS_PROBLEM, [])
    with pytest.raises(PlanSyntaxError):
        validate_texts(ROADS_DOMAIN, ROADS_PROBLEM, "drive a b")


# --- plan text ---------------------------------------------------------------------------------


def test_parse_sas_plan_text() -> None:
    text = (
        "; a comment\n(PICK-UP B1)\n\n  (stack b1  b2) ; trailing\n(noop)\n; cost = 3 (unit cost)\n"
    )
    assert parse_plan(text) == (
        PlanStep("pick-up", ("b1",)),
        PlanStep("stack", ("b1", "b2")),
        PlanStep("noop"),
    )
    assert [str(s) for s in parse_plan(text)] == ["(pick-up b1)", "(stack b1 b2)", "(noop)"]
    assert parse_plan("") == () == parse_plan("; cost = 0 (unit cost)\n")


def test_parse_a_list_of_steps() -> None:
    assert parse_plan(["pick-up b1", "(Stack B1 B2)", "  noop  "]) == (
        PlanStep("pick-up", ("b1",)),
        PlanStep("stack", ("b1", "b2")),
        PlanStep("noop"),
    )


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("(a b)\n\npick-up b2\n", 3),
        ("(a b\n", 1),
        ("(a)\n()\n", 2),
        ("(a (b))", 1),
        ("(a b) junk", 1),
        ("(a b)\n(caf\u00e9 b)", 2),
    ],
)
def test_junk_plan_text_names_the_line(text: str, line: int) -> None:
    with pytest.raises(PlanSyntaxError, match=rf"^line {line}: "):
        parse_plan(text)


@pytest.mark.parametrize(
    ("steps", "index"), [(["(a b)", "a (b"], 2), ([""], 1), (["a b; c"], 1), (["(a) (b)"], 1)]
)
def test_junk_plan_steps_name_the_step(steps: list[str], index: int) -> None:
    with pytest.raises(PlanSyntaxError, match=rf"^step {index}: "):
        parse_plan(steps)


def test_validate_accepts_steps_text_and_plan_steps(blocks: ParsedTask) -> None:
    expected = validate_plan(blocks, BLOCKS_PLAN)
    assert validate_plan(blocks, "\n".join(BLOCKS_PLAN)) == expected
    assert validate_plan(blocks, parse_plan(BLOCKS_PLAN)) == expected
    execution = execute_plan(blocks, BLOCKS_PLAN)
    assert isinstance(execution, Execution) and ("on", "b4", "b3") in execution.final_state
