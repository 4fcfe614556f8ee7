"""Plan cost against the best known cost of each task (issue 29).

A plan's cost is what the validator reports on the ground truth with the suite's own domain:
the sum of the action costs where the domain uses ``total-cost``, else its number of steps. The
best known cost of a task is the suite's optimum where it gives one (``pNN.meta.json``'s
``gt_cost``: DELTA's optimal plan length, in domains without action costs), else the cheapest
valid plan any system found for that task in the same run (every run of every system of a
suite counts). The cost ratio is the plan's cost over the best known one: 1.0 is as good as
known, and with a single system and no optimum it is 1.0 by construction. The run's best known
costs are found by ``app.benchmark.best_known``; this module holds what the records need.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum
from statistics import median
from typing import Any


class CostSource(StrEnum):
    OPTIMUM = "optimum"
    """The suite gives the task's optimal cost (``gt_cost``)."""
    BEST_IN_RUN = "best_in_run"
    """No optimum is given: the cheapest valid plan any system found for the task in the run."""


@dataclass(frozen=True)
class BestKnown:
    """The cost a task's plans are measured against, and where it comes from."""

    cost: int
    source: CostSource


def cost_ratio(cost: float | None, best: BestKnown | None) -> float | None:
    """``cost / best.cost``; None without a cost or a best known cost. A best known cost of 0
    (the goal already holds) gives 1.0 for the empty plan and None for any other: no finite
    ratio measures it."""
    if cost is None or best is None:
        return None
    if best.cost == 0:
        return 1.0 if cost == 0 else None
    return cost / best.cost


@dataclass(frozen=True)
class RatioSummary:
    """The cost ratios of a set of tasks: how many have one, their median and their worst."""

    tasks: int = 0
    median: float | None = None
    max: float | None = None

    @classmethod
    def of(cls, ratios: Iterable[float | None]) -> RatioSummary:
        values = [r for r in ratios if r is not None]
        if not values:
            return cls()
        return cls(len(values), median(values), max(values))

    def to_json(self) -> dict[str, Any]:
        return {"tasks": self.tasks, "median": _round(self.median), "max": _round(self.max)}


def _round(value: float | None) -> float | None:
    return None if value is None else round(value, 4)
