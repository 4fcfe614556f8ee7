"""The DUPLEX paper's success table: domains x systems, with the average row; the Markdown
report and the chart both draw it (``report``, ``chart``). Beside each success rate it keeps the
tasks' cost ratios against their best known costs (``app.benchmark.cost``), for the table's
cost columns."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from statistics import median

from app.benchmark.cost import cost_ratio
from app.benchmark.outcome import BenchReport, TaskResult, mean_cost

FAST_ALONE = "full (fast alone)"
"""The column of ``full``'s tasks its fast half solved before any repair: fast-only vs full."""


@dataclass(frozen=True)
class SuccessTable:
    """Success rates by domain (rows) and system (columns), in the order first seen."""

    domains: tuple[str, ...]
    systems: tuple[str, ...]
    rates: dict[tuple[str, str], float]
    """(domain, system) → success rate in [0, 1]; absent where that pair was not run."""
    cost_ratios: dict[tuple[str, str], tuple[float, ...]] = field(default_factory=dict)
    """(domain, system) → the cost ratio of each task with a valid plan and a best known cost."""

    def median_cost_ratio(self, domain: str, system: str) -> float | None:
        ratios = self.cost_ratios.get((domain, system), ())
        return median(ratios) if ratios else None

    def overall_cost_ratio(self, system: str) -> float | None:
        """The median over every domain's tasks pooled, not of the domains' medians (which
        would count a two-task domain as much as a ten-task one)."""
        ratios = [r for d in self.domains for r in self.cost_ratios.get((d, system), ())]
        return median(ratios) if ratios else None

    def average(self, system: str) -> float | None:
        """The unweighted mean over the domains this system ran (the paper's average row)."""
        values = [self.rates[(d, system)] for d in self.domains if (d, system) in self.rates]
        return sum(values) / len(values) if values else None


def success_table(reports: Sequence[BenchReport]) -> SuccessTable:
    """Aggregate reports by domain id; several suites of one domain pool their tasks."""
    domains: list[str] = []
    systems: list[str] = []
    solved: dict[tuple[str, str], float] = {}
    totals: dict[tuple[str, str], int] = {}
    ratios: dict[tuple[str, str], list[float]] = {}
    for report in reports:
        if report.domain not in domains:
            domains.append(report.domain)
        columns = [(report.system, report.solved, [p.cost_ratio for p in report.problems])]
        fast = report.fast_solved
        if fast is not None:
            columns.insert(0, (FAST_ALONE, fast, [_fast_ratio(p) for p in report.problems]))
        for system, count, task_ratios in columns:
            if system not in systems:
                systems.append(system)
            key = (report.domain, system)
            solved[key] = solved.get(key, 0.0) + count
            totals[key] = totals.get(key, 0) + report.total
            ratios.setdefault(key, []).extend(r for r in task_ratios if r is not None)
    rates = {k: solved[k] / totals[k] for k in totals if totals[k]}
    return SuccessTable(tuple(domains), tuple(systems), rates,
                        {k: tuple(v) for k, v in ratios.items()})


def _fast_ratio(problem: TaskResult) -> float | None:
    """``full``'s task as its fast half alone did it: the cost of the plans fast answered."""
    fast = [r for r in problem.runs if r.system_used == "fast"]
    return cost_ratio(mean_cost(fast), problem.best_known)
