"""The best known cost of each task of a run: the suite's optimum where it gives one, else the
cheapest valid plan any system found for the task in the run (``app.benchmark.cost``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from app.benchmark.cost import BestKnown, CostSource
from app.benchmark.outcome import BenchReport


def best_known_costs(reports: Sequence[BenchReport]) -> dict[tuple[str, str], BestKnown]:
    """(suite, task id) → the task's best known cost, over every report of the run; a task
    without an optimum whose runs found no valid plan has none."""
    optimum: dict[tuple[str, str], int] = {}
    found: dict[tuple[str, str], int] = {}
    for report in reports:
        for problem in report.problems:
            key = (report.suite, problem.id)
            for run in problem.runs:
                if run.gt_cost is not None:
                    optimum[key] = run.gt_cost
                if run.valid and run.plan_cost is not None:
                    found[key] = min(found.get(key, run.plan_cost), run.plan_cost)
    best = {key: BestKnown(cost, CostSource.BEST_IN_RUN) for key, cost in found.items()}
    best.update({key: BestKnown(cost, CostSource.OPTIMUM) for key, cost in optimum.items()})
    return best


def with_best_known(reports: Sequence[BenchReport]) -> list[BenchReport]:
    """The reports with each task's best known cost set (``TaskResult.best_known``)."""
    best = best_known_costs(reports)
    return [replace(report, problems=tuple(
        replace(problem, best_known=best.get((report.suite, problem.id)))
        for problem in report.problems)) for report in reports]
