"""``duplex bench --quality improve|optimal`` (issue 29): after a valid answer the bench runs the
service's plan improvement (app/benchmark/improve.py over app/planning/improve.py's schedule),
validates each cheaper plan on the ground truth and times it. End to end with real Fast Downward
on llmp blocksworld p04 (lama-first answers 16 steps, the optimum is 12); small budgets."""

from __future__ import annotations

import asyncio
import json
import time
from pathlib import Path

import pytest
from support.bench import bench_json, copy_suite, optimal_cost
from support.domains import builtin_domain

from app.benchmark.improve import improve_answer
from app.benchmark.outcome import INVALID_ON_GROUND_TRUTH, SOLVED, TaskOutcome
from app.benchmark.runner import BenchJob, improve
from app.benchmark.suite import load_suite
from app.benchmark.systems import BenchContext, SystemRun, ground_truth_text
from app.cli import main
from app.pipeline.evaluate import PlannerBudget
from app.planning import validate_texts
from app.planning.downward.solve import solve
from app.planning.improve import PlanQuality
from app.planning.model.pddl import rename_problem_domain

BENCH = Path(__file__).resolve().parents[3] / "shared" / "bench"
BLOCKS = BENCH / "llmp" / "blocksworld"
BUDGET = "3"
NEW_FIELDS = ("quality", "quality_budget_s", "quality_s", "improvements", "proven_optimal",
              "lower_bound")

pytestmark = [pytest.mark.skipif(not BLOCKS.is_dir(), reason="the shared bench data is not here"),
              pytest.mark.usefixtures("no_llm")]


@pytest.fixture
def p04(tmp_path: Path) -> Path:
    """llmp blocksworld p04 alone, in a suite folder named for the built-in domain."""
    return copy_suite(BLOCKS, tmp_path / "blocksworld", ("p04",))


def test_quality_first_is_the_answer_as_it_was(p04: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    data = bench_json(capsys, str(p04))
    (problem,) = data["problems"]
    assert problem["cost"] == 16 > optimal_cost(p04, "p04")  # lama-first's plan, not the optimum
    assert problem["time_to_first_s"] == problem["time_to_best_s"] == problem["time_s"]
    assert (problem["quality"], problem["quality_budget_s"], problem["improvements"],
            problem["proven_optimal"], problem["lower_bound"]) == ("first", None, 0, None, None)
    assert (data["quality"], data["improved_tasks"], data["proven_optimal_tasks"]) == (
        "first", 0, 0)
    assert main(["bench", str(p04)]) == 0
    assert "quality" not in capsys.readouterr().out


def test_quality_improve_reaches_the_optimum_later_than_the_first_plan(
    p04: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "out"
    data = bench_json(capsys, str(p04), "--quality", "improve", "--quality-budget", BUDGET,
                 "--out", str(out))
    (problem,) = data["problems"]
    best = optimal_cost(p04, "p04")
    assert problem["status"] == SOLVED and problem["cost"] == problem["plan_cost"] == best
    assert problem["plan_length"] == best  # unit costs: the plan held is the cheaper one
    assert problem["improvements"] >= 1
    assert problem["time_to_best_s"] > problem["time_to_first_s"] == problem["time_s"]
    assert 0 < problem["quality_s"] <= float(BUDGET) + 1
    # A proof is of the oracle's problem, the ground truth's own: the bound is the optimum.
    assert problem["lower_bound"] in (None, best) and (
        problem["proven_optimal"] is (problem["lower_bound"] == best))
    assert data["median_time_to_best_s"] == problem["time_to_best_s"]
    assert data["improved_tasks"] == 1 and data["quality"] == "improve"
    text = (out / "report.md").read_text()
    # The paper table keeps its shape; its cost column is the improved plan's.
    assert "| domain | oracle | oracle cost |" in text and "| blocksworld | 100.0 |" in text
    assert "--quality improve, 3 s a plan" in text
    assert "| improvements | proven optimal | lower bound |" in text
    stored = json.loads((out / "tasks" / "blocksworld" / "oracle" / "p04.0.json").read_text())
    assert {k: stored[k] for k in ("plan_cost", "improvements", "time_to_best_s")} == {
        "plan_cost": best, "improvements": problem["improvements"],
        "time_to_best_s": problem["time_to_best_s"]}


def test_quality_optimal_proves_the_optimum(p04: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    data = bench_json(capsys, str(p04), "--quality", "optimal", "--quality-budget", BUDGET)
    (problem,) = data["problems"]
    best = optimal_cost(p04, "p04")
    assert problem["cost"] == problem["lower_bound"] == best and problem["proven_optimal"]
    assert data["proven_optimal_tasks"] == 1
    assert main(["bench", str(p04), "--quality", "optimal", "--quality-budget", BUDGET]) == 0
    assert "quality optimal: 1 improved, 1 proven optimal" in capsys.readouterr().out


def test_a_resumed_run_reuses_only_runs_of_the_quality_asked_and_old_runs_read_back(
    p04: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "out"
    stored = out / "tasks" / "blocksworld" / "oracle" / "p04.0.json"
    first = bench_json(capsys, str(p04), "--out", str(out))["problems"][0]
    # A run stored before --quality existed: none of its fields.
    old = {k: v for k, v in json.loads(stored.read_text()).items() if k not in NEW_FIELDS}
    stored.write_text(json.dumps(old))
    again = bench_json(capsys, str(p04), "--out", str(out))["problems"][0]
    assert again["time_s"] == first["time_s"] and again["quality"] == "first"  # reused
    assert again["improvements"] == 0 and again["proven_optimal"] is None
    improved = bench_json(capsys, str(p04), "--out", str(out), "--quality", "improve",
                     "--quality-budget", BUDGET)["problems"][0]
    assert improved["improvements"] >= 1 and improved["time_s"] != first["time_s"]  # rerun
    resumed = bench_json(capsys, str(p04), "--out", str(out), "--quality", "improve",
                    "--quality-budget", BUDGET)["problems"][0]
    assert resumed == improved  # reused: the same quality and budget
    assert TaskOutcome.from_json(json.loads(stored.read_text())).improvements >= 1


def test_a_budget_that_is_not_positive_is_refused(p04: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", str(p04), "--quality", "improve", "--quality-budget", "0"]) == 2
    assert "--quality-budget must be a positive" in capsys.readouterr().err


# --- one improvement, with a system's own problem -------------------------------------------


def context(quality: PlanQuality) -> BenchContext:
    return BenchContext(llm=None, slow_llm=None, planner_slots=asyncio.Semaphore(1),
                        budget=PlannerBudget(), slow_budget=PlannerBudget(), quality=quality,
                        quality_budget_s=float(BUDGET))


def test_a_cheaper_plan_invalid_on_the_ground_truth_is_a_wrong_success(p04: Path) -> None:
    suite = load_suite(p04)
    (task,) = suite.tasks
    spec = builtin_domain("blocksworld")
    truth = ground_truth_text(suite, task)
    plan = solve(suite.domain_text, truth).plan
    # The system read one goal fact less: its problem has cheaper plans the truth refuses.
    misread = rename_problem_domain(truth.replace("(on b1 b2)", ""), spec.model.name)
    cost = validate_texts(suite.domain_text, truth, plan).cost
    assert cost is not None
    run = SystemRun(plan=tuple(plan), system_used="fast", problem_pddl=misread)
    judged = TaskOutcome(id=task.id, status=SOLVED, valid=True, time_s=0.5, plan_cost=cost,
                         plan_length=len(plan), time_to_first_s=0.5, time_to_best_s=0.5)
    job = BenchJob(suite, spec, "fast")
    outcome = asyncio.run(improve(context(PlanQuality.IMPROVE), job, task, run, judged,
                                  time.perf_counter()))
    assert outcome.status == INVALID_ON_GROUND_TRUTH and not outcome.valid
    assert outcome.wrong_success and outcome.plan_cost is None and outcome.improvements >= 1
    assert "invalid on the ground truth" in outcome.message


def test_a_plan_made_on_no_problem_of_the_system_s_is_not_searched(p04: Path) -> None:
    suite = load_suite(p04)
    (task,) = suite.tasks
    plan = solve(suite.domain_text, ground_truth_text(suite, task)).plan
    run = SystemRun(plan=tuple(plan), system_used="llm-as-planner")  # no problem_pddl
    held = asyncio.run(improve_answer(context(PlanQuality.OPTIMAL), builtin_domain(
        "blocksworld"), suite, task, run, cost=len(plan)))
    assert (held.plan, held.improvements, held.steps, held.proven_optimal) == (
        tuple(plan), 0, 0, None)
