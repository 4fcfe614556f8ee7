"""The DUPLEX paper's success table: domains x systems, with the average row; the Markdown
report and the chart both draw it (``report``, ``chart``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from app.benchmark.outcome import BenchReport

FAST_ALONE = "full (fast alone)"
"""The column of ``full``'s tasks its fast half solved before any repair: fast-only vs full."""


@dataclass(frozen=True)
class SuccessTable:
    """Success rates by domain (rows) and system (columns), in the order first seen."""

    domains: tuple[str, ...]
    systems: tuple[str, ...]
    rates: dict[tuple[str, str], float]
    """(domain, system) → success rate in [0, 1]; absent where that pair was not run."""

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
    for report in reports:
        if report.domain not in domains:
            domains.append(report.domain)
        columns = [(report.system, report.solved)]
        fast = report.fast_solved
        if fast is not None:
            columns.insert(0, (FAST_ALONE, fast))
        for system, count in columns:
            if system not in systems:
                systems.append(system)
            key = (report.domain, system)
            solved[key] = solved.get(key, 0.0) + count
            totals[key] = totals.get(key, 0) + report.total
    rates = {k: solved[k] / totals[k] for k in totals if totals[k]}
    return SuccessTable(tuple(domains), tuple(systems), rates)
