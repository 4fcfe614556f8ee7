"""The bench's two trust measures: extraction precision/recall against the ground truth
(``app.benchmark.scores``, on hand-made cases) and wrong successes (a plan answered as a success,
invalid on the ground truth), end to end through ``duplex bench`` on a suite whose ground truth
says something else than its text."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from app.benchmark.outcome import INVALID_ON_GROUND_TRUTH, SOLVED, TaskOutcome
from app.benchmark.scores import ExtractionScores, SetScore, score_extraction, total
from app.cli import main
from app.planning.model.extraction import Extraction, Fact, ObjectDecl
from app.planning.model.pddl import ProblemModel, parse_task

DOMAIN = """
(define (domain tiny)
  (:requirements :strips :typing :negative-preconditions)
  (:types room ball - object)
  (:constants hall - room)
  (:predicates (at ?b - ball ?r - room) (connected ?a - room ?b - room))
  (:action roll
    :parameters (?b - ball ?from - room ?to - room)
    :precondition (and (at ?b ?from) (connected ?from ?to))
    :effect (and (not (at ?b ?from)) (at ?b ?to))))
"""
PROBLEM = """
(define (problem t1) (:domain tiny)
  (:objects kitchen - room red blue - ball)
  (:init (at red hall) (at blue kitchen) (connected hall kitchen))
  (:goal (and (at red kitchen) (not (at blue kitchen)))))
"""
CONSTANTS = ("hall",)


@pytest.fixture
def truth() -> ProblemModel:
    return parse_task(DOMAIN, PROBLEM).problem


@pytest.fixture
def exact(truth: ProblemModel) -> Extraction:
    return Extraction.from_problem(truth)


def pr(score: SetScore) -> tuple[float, float]:
    return round(score.precision, 4), round(score.recall, 4)


def scores(extraction: Extraction, truth: ProblemModel,
           constants: tuple[str, ...] = CONSTANTS) -> ExtractionScores:
    result = score_extraction(extraction, truth, constants=constants)
    assert result is not None
    return result


def test_the_ground_truths_own_facts_score_one_everywhere(
    exact: Extraction, truth: ProblemModel,
) -> None:
    result = scores(exact, truth)
    assert [pr(s) for s in (result.objects, result.init, result.goal)] == [(1.0, 1.0)] * 3
    # hall is a domain constant: three objects, not four.
    assert (result.objects.matched, result.init.truth, result.goal.truth) == (3, 3, 2)


def test_a_missing_goal_fact_lowers_goal_recall_only(
    exact: Extraction, truth: ProblemModel,
) -> None:
    result = scores(replace(exact, goal=exact.goal[1:]), truth)
    assert pr(result.goal) == (1.0, 0.5)
    assert pr(result.objects) == pr(result.init) == (1.0, 1.0)


def test_an_invented_object_lowers_object_precision_only(
    exact: Extraction, truth: ProblemModel,
) -> None:
    invented = replace(exact, objects=(*exact.objects, ObjectDecl("green", "ball")))
    result = scores(invented, truth)
    assert pr(result.objects) == (0.75, 1.0)
    assert pr(result.goal) == (1.0, 1.0)


def test_domain_constants_are_not_objects(exact: Extraction, truth: ProblemModel) -> None:
    with_constant = replace(exact, objects=(*exact.objects, ObjectDecl("hall", "room")))
    assert pr(scores(with_constant, truth).objects) == (1.0, 1.0)
    assert pr(scores(with_constant, truth, constants=()).objects) == (0.75, 1.0)


def test_an_object_of_the_wrong_type_is_a_mismatch(exact: Extraction, truth: ProblemModel) -> None:
    retyped = tuple(ObjectDecl(o.name, "room" if o.name == "red" else o.type)
                    for o in exact.objects)
    result = scores(replace(exact, objects=retyped), truth)
    assert pr(result.objects) == (round(2 / 3, 4), round(2 / 3, 4))


def test_case_is_normalised_but_nothing_else(exact: Extraction, truth: ProblemModel) -> None:
    shouting = Extraction(
        objects=tuple(ObjectDecl(o.name.upper(), (o.type or "").upper()) for o in exact.objects),
        init=tuple(Fact(f.predicate.upper(), tuple(a.upper() for a in f.args))
                   for f in exact.init),
        goal=exact.goal,
    )
    result = scores(shouting, truth)
    assert [pr(s) for s in (result.objects, result.init)] == [(1.0, 1.0)] * 2
    # A name the text's wording might map onto the ground truth's still differs from it.
    renamed = Extraction(
        objects=tuple(ObjectDecl("red_ball" if o.name == "red" else o.name, o.type)
                      for o in exact.objects),
        init=exact.init, goal=exact.goal,
    )
    assert pr(scores(renamed, truth).objects) == (round(2 / 3, 4), round(2 / 3, 4))


def test_a_goal_facts_sign_counts(exact: Extraction, truth: ProblemModel) -> None:
    flipped = tuple(Fact(f.predicate, f.args, not f.negated) if f.negated else f
                    for f in exact.goal)
    assert pr(scores(replace(exact, goal=flipped), truth).goal) == (0.5, 0.5)


def test_nothing_extracted_scores_zero_and_nothing_to_find_scores_one(
    truth: ProblemModel,
) -> None:
    result = scores(Extraction(), truth)
    assert [pr(s) for s in (result.objects, result.init, result.goal)] == [(0.0, 0.0)] * 3
    assert pr(SetScore.of([], [])) == (1.0, 1.0)
    assert pr(SetScore.of(["x"], [])) == (0.0, 0.0)


def test_a_goal_beyond_a_conjunction_has_no_scores(exact: Extraction) -> None:
    disjunctive = PROBLEM.replace("(and (at red kitchen)", "(or (at red kitchen)")
    assert score_extraction(exact, parse_task(DOMAIN, disjunctive).problem) is None


def test_suite_scores_are_micro_averaged(exact: Extraction, truth: ProblemModel) -> None:
    good = scores(exact, truth)  # goal: 2 of 2
    bad = scores(replace(exact, goal=(Fact("at", ("blue", "hall")),)), truth)  # goal: 0 of 2
    summed = total([good, None, bad])
    assert summed is not None
    assert (summed.goal.matched, summed.goal.extracted, summed.goal.truth) == (2, 3, 4)
    assert pr(summed.goal) == (round(2 / 3, 4), 0.5)  # a macro-average would say 0.5 / 0.5
    assert total([None, None]) is None


def test_an_outcome_with_scores_survives_the_task_store(
    exact: Extraction, truth: ProblemModel,
) -> None:
    outcome = TaskOutcome(id="p01", status=INVALID_ON_GROUND_TRUTH, valid=False, time_s=1.0,
                          extraction_scores=scores(replace(exact, goal=exact.goal[:1]), truth))
    data = json.loads(json.dumps(outcome.to_json()))
    assert data["wrong_success"] is True
    assert data["extraction_scores"]["goal"] == {"precision": 1.0, "recall": 0.5, "matched": 1,
                                                 "extracted": 1, "truth": 2}
    assert TaskOutcome.from_json(data) == outcome
    assert not replace(outcome, status=SOLVED, valid=True).wrong_success


# --- wrong successes, end to end -----------------------------------------------------------

BLOCKS = Path(__file__).resolve().parents[3] / "shared" / "bench" / "llmp" / "blocksworld"
TEXT_GOAL = "(on b2 b3)\n(on b3 b1))"
"""p02's goal as its ground truth writes it; the text says the same."""


@pytest.fixture
def lying_suite(tmp_path: Path) -> Path:
    """blocksworld p02 three times: p01 as it is; p02 whose ground truth wants another tower
    than the text (a plan for the text is invalid there); p03 whose ground truth has a fourth
    block the text never mentions (the plan stays valid, the extraction is still incomplete)."""
    if not BLOCKS.is_dir():
        pytest.skip("the shared bench data is not here")
    suite = tmp_path / "blocksworld"
    suite.mkdir()
    (suite / "domain.pddl").write_text((BLOCKS / "domain.pddl").read_text())
    text, truth = (BLOCKS / "p02.nl").read_text(), (BLOCKS / "p02.pddl").read_text()
    assert TEXT_GOAL in truth
    other_tower = truth.replace(TEXT_GOAL, "(on b2 b3)\n(on b1 b2))")
    extra_block = truth.replace("b1 b2 b3 )", "b1 b2 b3 b4 )").replace(
        "(clear b1)", "(clear b1)\n(on-table b4)\n(clear b4)")
    for task, problem in (("p01", truth), ("p02", other_tower), ("p03", extra_block)):
        (suite / f"{task}.nl").write_text(text)
        (suite / f"{task}.pddl").write_text(problem)
    return suite


def run_bench(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[list[dict[str, Any]], str]:
    code = main(["bench", *argv, "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    data = json.loads(captured.out)
    return (data if isinstance(data, list) else [data]), captured.err


def test_a_reported_success_invalid_on_the_ground_truth_is_a_wrong_success(
    lying_suite: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    for name in ("BASE_URL", "MODEL", "API_KEY"):
        monkeypatch.delenv(f"DUPLEX_FAST_LLM_{name}", raising=False)
    out = tmp_path / "out"
    (oracle, rules), _ = run_bench(capsys, str(lying_suite), "--system", "oracle",
                                   "--system", "rules", "--time-limit", "20", "--out", str(out))

    # The rules read the text, plan for it and validate that plan on what they read: a success
    # to them. On p02's ground truth that plan is invalid.
    p01, p02, p03 = rules["problems"]
    assert [p["status"] for p in rules["problems"]] == ["solved", INVALID_ON_GROUND_TRUTH, "solved"]
    assert [p["wrong_success"] for p in rules["problems"]] == [False, True, False]
    assert rules["wrong_successes"] == 1 and p02["wrong_successes"] == 1
    assert p02["extraction_scores"]["goal"]["precision"] == 0.5
    assert p02["extraction_scores"]["goal"]["recall"] == 0.5
    assert p01["extraction_scores"]["goal"]["recall"] == 1.0
    # p03: solvable, its plan valid, and still not the ground truth's problem.
    assert p03["valid"] is True
    assert p03["extraction_scores"]["objects"] == {"precision": 1.0, "recall": 0.75,
                                                   "matched": 3, "extracted": 3, "truth": 4}
    assert p03["extraction_scores"]["init"]["recall"] == round(5 / 7, 4)
    # Micro-averaged over the suite: goal 5 of 6 found, init 15 of 17.
    suite_goal = rules["extraction_scores"]["goal"]
    assert (suite_goal["matched"], suite_goal["extracted"], suite_goal["truth"]) == (5, 6, 6)
    assert rules["extraction_scores"]["init"]["recall"] == round(15 / 17, 4)

    # The oracle plans the ground truth's own facts: never wrong, always exact.
    assert oracle["wrong_successes"] == 0
    for section in ("objects", "init", "goal"):
        assert oracle["extraction_scores"][section]["precision"] == 1.0
        assert oracle["extraction_scores"][section]["recall"] == 1.0

    markdown = (out / "report.md").read_text()
    assert ("| blocksworld | rules | 3 | 1 | 0 | 0 | 0 | 1.00 | 0.90 | 1.00 | 0.88 | 0.83 | 0.83 |"
            in markdown)
    assert "| blocksworld | oracle | 3 | 0 | 0 | 0 | 0 | 1.00 | 1.00 |" in markdown
    assert json.loads((out / "report.json").read_text())["wrong_successes"] == 1
