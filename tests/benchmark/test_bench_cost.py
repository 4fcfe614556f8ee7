"""Plan cost against the best known cost (issue 29): the suite's optimum where it gives one
(``pNN.meta.json``), else the cheapest plan of the run; time to the first and to the best plan.
End to end through ``duplex bench`` with real Fast Downward, and the best-known rules on
hand-made outcomes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from support.bench import bench_json, copy_suite, optimal_cost

from app.benchmark.best_known import best_known_costs, with_best_known
from app.benchmark.cost import BestKnown, CostSource
from app.benchmark.outcome import SOLVED, BenchReport, TaskOutcome, TaskResult
from app.benchmark.report import markdown
from app.cli import main

BENCH = Path(__file__).resolve().parents[3] / "shared" / "bench"
BLOCKS = BENCH / "llmp" / "blocksworld"
CLEAN = BENCH / "delta" / "clean"
COST_FIELDS = {"cost", "best_known_cost", "best_known_source", "cost_ratio", "time_to_first_s",
               "time_to_best_s"}
AGGREGATES = {"cost_ratio_tasks", "median_cost_ratio", "max_cost_ratio",
              "median_time_to_first_s", "median_time_to_best_s"}

pytestmark = [pytest.mark.skipif(not BLOCKS.is_dir(), reason="the shared bench data is not here"),
              pytest.mark.usefixtures("no_llm")]


def test_without_an_optimum_each_task_is_measured_against_the_cheapest_plan_of_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    suite = copy_suite(BLOCKS, tmp_path / "blocksworld", ("p01", "p02", "p03"))
    out = tmp_path / "out"
    data = bench_json(capsys, str(suite), "--system", "oracle", "--system", "rules",
                      "--time-limit", "20", "--out", str(out))
    cheapest = {p["id"]: min(q["plan_cost"] for r in data for q in r["problems"]
                             if q["id"] == p["id"]) for p in data[0]["problems"]}
    for report in data:
        assert set(report) >= AGGREGATES
        for problem in report["problems"]:
            assert set(problem) >= COST_FIELDS
            assert problem["cost"] == problem["plan_cost"]
            assert problem["best_known_cost"] == cheapest[problem["id"]]
            assert problem["best_known_source"] == "best_in_run"
            assert problem["cost_ratio"] == 1.0
            # One answer a system: it is also the best plan it held.
            assert problem["time_to_first_s"] == problem["time_to_best_s"] == problem["time_s"]
        assert report["cost_ratio_tasks"] == 3
        assert report["median_cost_ratio"] == report["max_cost_ratio"] == 1.0
    # p01's goal already holds: the empty plan is as cheap as known.
    assert data[0]["problems"][0]["cost"] == data[0]["problems"][0]["best_known_cost"] == 0
    text = (out / "report.md").read_text()
    assert "| domain | oracle | rules | oracle cost | rules cost |" in text
    assert "| blocksworld | 100.0 | 100.0 | 1.00 | 1.00 |" in text
    assert "| **average** | **100.0** | **100.0** | **1.00** | **1.00** |" in text
    summary = json.loads((out / "report.json").read_text())
    assert summary["median_cost_ratio"] == {"blocksworld": {"oracle": 1.0, "rules": 1.0}}
    assert summary["cost_ratio"]["rules"] == {"tasks": 3, "median": 1.0, "max": 1.0}


def test_an_optimum_the_suite_gives_is_the_best_known_cost(
    tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    suite = copy_suite(BLOCKS, tmp_path / "blocksworld", ("p02", "p04"))
    optimum = optimal_cost(suite, "p04")
    (suite / "p04.meta.json").write_text(json.dumps({"gt_cost": optimum}))
    data = bench_json(capsys, str(suite), "--time-limit", "20")
    p02, p04 = data["problems"]
    assert p02["best_known_source"] == "best_in_run" and p02["cost_ratio"] == 1.0
    assert p04["best_known_cost"] == optimum and p04["best_known_source"] == "optimum"
    # blocksworld plans with lama-first, which promises no optimal plan: the ratio says how far.
    assert p04["cost"] >= optimum
    assert p04["cost_ratio"] == round(p04["cost"] / optimum, 4)
    assert data["max_cost_ratio"] == p04["cost_ratio"]
    assert data["median_cost_ratio"] == round((1.0 + p04["cost"] / optimum) / 2, 4)
    code = main(["bench", str(suite), "--time-limit", "20"])
    text = capsys.readouterr().out
    assert code == 0
    assert (f"cost ratio median {data['median_cost_ratio']:.2f}, max "
            f"{data['max_cost_ratio']:.2f} over 2 tasks") in text


@pytest.mark.skipif(not CLEAN.is_dir(), reason="the DELTA suites are not here")
def test_delta_s_gt_cost_is_the_optimum_its_optimal_plans_reach(
    tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    suite = copy_suite(CLEAN, tmp_path / "clean", ("p01",),
                       extras=("observation.json", "meta.json"))
    gt_cost = json.loads((suite / "p01.meta.json").read_text())["gt_cost"]
    data = bench_json(capsys, str(suite))
    (problem,) = data["problems"]
    assert problem["status"] == "solved"
    assert problem["best_known_cost"] == gt_cost and problem["best_known_source"] == "optimum"
    assert problem["cost"] == gt_cost and problem["cost_ratio"] == 1.0


def test_repeats_report_the_mean_cost_and_times(
    tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    suite = copy_suite(BLOCKS, tmp_path / "blocksworld", ("p02",))
    out = tmp_path / "out"
    data = bench_json(capsys, str(suite), "--repeat", "2", "--out", str(out))
    (problem,) = data["problems"]
    runs = [json.loads((out / "tasks" / "blocksworld" / "oracle" / f"p02.{n}.json").read_text())
            for n in (0, 1)]
    assert problem["cost"] == runs[0]["plan_cost"] == runs[1]["plan_cost"]
    # The stored runs' times are rounded to 1e-4 s: their mean matches to that.
    first = pytest.approx(sum(r["time_to_first_s"] for r in runs) / 2, abs=2e-4)
    assert problem["time_to_first_s"] == problem["time_to_best_s"] == first
    assert data["median_time_to_first_s"] == problem["time_to_first_s"]


def test_runs_stored_before_the_times_were_kept_read_back_with_them(
    tmp_path: Path, capsys: pytest.CaptureFixture[str],
) -> None:
    suite = copy_suite(BLOCKS, tmp_path / "blocksworld", ("p02",))
    out = tmp_path / "out"
    bench_json(capsys, str(suite), "--out", str(out))
    stored = out / "tasks" / "blocksworld" / "oracle" / "p02.0.json"
    old = {k: v for k, v in json.loads(stored.read_text()).items()
           if k not in ("time_to_first_s", "time_to_best_s")}
    stored.write_text(json.dumps(old))
    (problem,) = bench_json(capsys, str(suite), "--out", str(out))["problems"]
    assert problem["time_to_first_s"] == problem["time_to_best_s"] == old["time_s"]
    assert problem["cost_ratio"] == 1.0


# --- the best known cost, on hand-made outcomes --------------------------------------------


def solved(task: str, cost: int, *, gt_cost: int | None = None,
           system_used: str = "fast") -> TaskOutcome:
    return TaskOutcome(id=task, status=SOLVED, valid=True, time_s=1.0, plan_length=cost,
                       plan_cost=cost, gt_cost=gt_cost, system_used=system_used,
                       time_to_first_s=1.0, time_to_best_s=1.0)


def failed(task: str, *, gt_cost: int | None = None) -> TaskOutcome:
    return TaskOutcome(id=task, status="unsolvable", valid=False, time_s=1.0, gt_cost=gt_cost)


def report(system: str, *runs: TaskOutcome, suite: str = "s") -> BenchReport:
    return BenchReport(suite=suite, system=system, domain="d",
                       problems=tuple(TaskResult(r.id, (r,)) for r in runs))


def test_the_best_known_cost_is_the_optimum_else_the_cheapest_valid_plan_of_any_system() -> None:
    reports = [
        report("a", solved("p1", 12), solved("p2", 7, gt_cost=5), failed("p3"),
               failed("p4", gt_cost=3)),
        report("b", solved("p1", 10), solved("p2", 9, gt_cost=5), failed("p3")),
        report("a", solved("p1", 4), suite="other"),
    ]
    best = best_known_costs(reports)
    assert best == {
        ("s", "p1"): BestKnown(10, CostSource.BEST_IN_RUN),
        ("s", "p2"): BestKnown(5, CostSource.OPTIMUM),
        ("s", "p4"): BestKnown(3, CostSource.OPTIMUM),
        ("other", "p1"): BestKnown(4, CostSource.BEST_IN_RUN),
    }
    a, b, other = with_best_known(reports)
    assert [p.cost_ratio for p in a.problems] == [1.2, 1.4, None, None]
    assert [p.cost_ratio for p in b.problems] == [1.0, 1.8, None]
    assert other.problems[0].cost_ratio == 1.0
    assert a.cost_ratios.tasks == 2 and a.cost_ratios.median == pytest.approx(1.3)
    assert a.cost_ratios.max == pytest.approx(1.4)
    entry = a.to_json()["problems"][1]
    assert entry["best_known_cost"] == 5 and entry["best_known_source"] == "optimum"
    assert entry["cost"] == 7 and entry["cost_ratio"] == 1.4
    assert a.to_json()["problems"][2]["best_known_cost"] is None


def test_a_costlier_plan_where_the_goal_already_holds_has_no_finite_ratio() -> None:
    a, b = with_best_known([report("a", solved("p1", 0)), report("b", solved("p1", 2))])
    assert a.problems[0].cost_ratio == 1.0 and b.problems[0].cost_ratio is None
    assert b.to_json()["median_cost_ratio"] is None and b.to_json()["cost_ratio_tasks"] == 0


def test_the_table_s_cost_column_pools_a_system_s_tasks_over_its_domains() -> None:
    reports = with_best_known([
        report("a", solved("p1", 12), solved("p2", 6)), report("b", solved("p1", 10),
                                                               solved("p2", 6)),
        report("a", solved("q1", 30, gt_cost=10), suite="t"),
    ])
    text = markdown([*reports[:2], BenchReport("t", "a", "e", reports[2].problems)])
    assert "| d | 100.0 | 100.0 | 1.10 | 1.00 |" in text
    assert "| e | 100.0 | - | 3.00 | - |" in text
    # The median of a's three tasks (1.0, 1.2, 3.0), not the mean of the two domains' medians.
    assert "| **average** | **100.0** | **100.0** | **1.20** | **1.00** |" in text
