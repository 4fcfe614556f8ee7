"""Measure plan quality: lama-first's first plan against the optimum, and what quality=optimal answers.

For each task of the shared suites (read in place, never copied): lama-first alone, seq-opt-lmcut
alone with ``--budget`` seconds (the optimum when it proves one), and ``solve_for_quality`` with
``quality=optimal`` under ``--limit`` seconds, as ``POST /v1/solve`` runs it (lama-first, then
LM-cut A* with the time left). Every plan counted is validated on the suite's own domain. Prints a
Markdown table (the rows as JSON with --json).

    python perf/plan_quality.py [--tasks llmp/blocksworld:p10 ...] [--budget 60] [--limit 10]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.benchmark.suite import load_suite
from app.benchmark.systems import ground_truth_text
from app.planning.downward.configs import DEFAULT_CONFIG
from app.planning.downward.portfolio import solve_with
from app.planning.downward.solve import Outcome, SolveResult, SolverLimits
from app.planning.quality import DEFAULT_OPTIMAL_CONFIG, Quality, solve_for_quality
from app.planning.validate.validator import validate_texts

BENCH = Path(__file__).resolve().parents[2] / "shared" / "bench"
TASKS = (
    "llmp/blocksworld:p04", "llmp/blocksworld:p08", "llmp/blocksworld:p09",
    "llmp/blocksworld:p10", "llmp/grippers:p02", "llmp/grippers:p07", "llmp/grippers:p09",
    "llmp/storage:p05", "llmp/storage:p08", "llmp/storage:p09", "visitall:p01", "visitall:p10",
    "llmp/tyreworld:p01", "llmp/tyreworld:p03", "llmp/barman:p01",
)
"""Suite folder (under ../shared/bench) and task id: the tasks of these suites where lama-first's
first plan is longer than the optimum (a scan of p01-p10 at 8 s each), and three whose optimum
LM-cut does not prove within 8 s (storage p09, tyreworld p03) or a minute (barman p01)."""
MEMORY_MB = 4096


@dataclass(frozen=True)
class Row:
    task: str
    lama_cost: int | None
    lama_s: float
    optimal_cost: int | None
    """seq-opt-lmcut's cost, when it proved one within the budget."""
    optimal_s: float
    answered_cost: int | None
    """What quality=optimal answered under the limit."""
    answered_optimal: bool
    answered_lower_bound: int | None
    answered_config: str
    answered_s: float
    """Planner time of both searches."""
    answered_wall_s: float
    """The whole call: both searches, validation, and whatever stopping the last one took."""


def _valid_cost(domain: str, problem: str, result: SolveResult) -> int | None:
    if result.outcome is not Outcome.SOLVED:
        return None
    verdict = validate_texts(domain, problem, list(result.plan))
    return verdict.cost if verdict.valid else None


def measure(name: str, budget_s: float, limit_s: float) -> Row:
    folder, task_id = name.split(":")
    suite = load_suite(BENCH / folder)
    task = next(t for t in suite.tasks if t.id == task_id)
    domain, problem = suite.domain_text, ground_truth_text(suite, task)

    def limits(seconds: float) -> SolverLimits:
        return SolverLimits(time_limit_s=seconds, memory_limit_mb=MEMORY_MB)

    lama = solve_with(domain, problem, config=DEFAULT_CONFIG, limits=limits(budget_s))
    best = solve_with(domain, problem, config=DEFAULT_OPTIMAL_CONFIG, limits=limits(budget_s))
    started = time.monotonic()
    answer = solve_for_quality(domain, problem, quality=Quality.OPTIMAL, config=DEFAULT_CONFIG,
                               limits=limits(limit_s))
    wall_s = time.monotonic() - started
    return Row(
        task=name, lama_cost=_valid_cost(domain, problem, lama),
        lama_s=round(lama.planner_time_s, 2),
        optimal_cost=_valid_cost(domain, problem, best), optimal_s=round(best.planner_time_s, 2),
        answered_cost=_valid_cost(domain, problem, answer.result),
        answered_optimal=answer.optimal, answered_lower_bound=answer.lower_bound,
        answered_config=answer.result.config, answered_s=round(answer.result.planner_time_s, 2),
        answered_wall_s=round(wall_s, 2),
    )


def _cost(cost: int | None) -> str:
    return "—" if cost is None else str(cost)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="*", default=list(TASKS), help="folder:task, e.g. "
                        "llmp/blocksworld:p10 (default: a fixed dozen)")
    parser.add_argument("--budget", type=float, default=60.0,
                        help="seconds for lama-first and for seq-opt-lmcut alone")
    parser.add_argument("--limit", type=float, default=10.0,
                        help="the request's time limit for quality=optimal (the fast default)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = []
    for name in args.tasks:
        row = measure(name, args.budget, args.limit)
        rows.append(row)
        print(json.dumps(asdict(row)), file=sys.stderr, flush=True)
    if args.json:
        print(json.dumps([asdict(r) for r in rows], indent=2))
        return
    print(f"| task | lama-first: cost, s | seq-opt-lmcut ({args.budget:.0f} s): cost, s "
          f"| quality=optimal ({args.limit:.0f} s): cost, proven, lower bound, config "
          "| its planner s, wall s |")
    print("|---|---|---|---|---|")
    for r in rows:
        optimal = f"{_cost(r.optimal_cost)}, {r.optimal_s:.2f}" if r.optimal_cost is not None \
            else f"not proven, {r.optimal_s:.1f}"
        print(f"| {r.task} | {_cost(r.lama_cost)}, {r.lama_s:.2f} | {optimal} | "
              f"{_cost(r.answered_cost)}, {'yes' if r.answered_optimal else 'no'}, "
              f"{_cost(r.answered_lower_bound)}, {r.answered_config} | {r.answered_s:.2f}, "
              f"{r.answered_wall_s:.2f} |")


if __name__ == "__main__":
    main()
