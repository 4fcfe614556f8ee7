"""Measure the planner portfolio against lama-first on ground-truth problems.

For each task: lama-first at ``--lama-limit`` seconds, the portfolio at ``--budget`` seconds; a
plan counts only when it validates on the suite's own domain. Prints a Markdown table (and the
rows as JSON with --json). Long: every unsolved task costs its whole budget.

    python perf/portfolio.py SUITE [SUITE ...] [--tasks p04 p05] [--budget 500] [--lama-limit 60]
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.benchmark.suite import load_suite
from app.benchmark.systems import ground_truth_text
from app.planning.downward.configs import DEFAULT_PORTFOLIO
from app.planning.downward.portfolio import solve_with
from app.planning.downward.solve import Outcome, SolverLimits
from app.planning.validate.validator import validate_texts


@dataclass(frozen=True)
class Row:
    suite: str
    task: str
    config: str
    outcome: str
    valid: bool
    time_s: float
    cost: int | None
    winner: str


def _run(suite_name: str, domain: str, task_id: str, problem: str, config: str,
         limit_s: float) -> Row:
    result = solve_with(domain, problem, config=config,
                        limits=SolverLimits(time_limit_s=limit_s, memory_limit_mb=4096))
    # An empty plan is a plan where the goal already holds; the validator says so.
    solved = result.outcome is Outcome.SOLVED
    valid = solved and validate_texts(domain, problem, list(result.plan)).valid
    return Row(suite_name, task_id, config, str(result.outcome), valid,
               round(result.planner_time_s, 1), result.cost, result.config)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("suites", nargs="+", type=Path)
    parser.add_argument("--tasks", nargs="*", help="task ids (default: all)")
    parser.add_argument("--budget", type=float, default=500.0)
    parser.add_argument("--lama-limit", type=float, default=60.0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows: list[Row] = []
    for path in args.suites:
        suite = load_suite(path)
        for task in suite.tasks:
            if args.tasks and task.id not in args.tasks:
                continue
            problem = ground_truth_text(suite, task)
            for config, limit in (("lama-first", args.lama_limit), (DEFAULT_PORTFOLIO, args.budget)):
                row = _run(suite.name, suite.domain_text, task.id, problem, config, limit)
                rows.append(row)
                print(json.dumps(asdict(row)), file=sys.stderr, flush=True)
    if args.json:
        print(json.dumps([asdict(r) for r in rows], indent=2))
        return
    print(f"| suite | task | lama-first ({args.lama_limit:.0f} s) | portfolio ({args.budget:.0f} s) "
          "| found by |")
    print("|---|---|---|---|---|")
    by_task: dict[tuple[str, str], dict[str, Row]] = {}
    for row in rows:
        by_task.setdefault((row.suite, row.task), {})[row.config] = row
    for (suite_name, task_id), pair in by_task.items():
        cells = []
        for config in ("lama-first", DEFAULT_PORTFOLIO):
            r = pair[config]
            cells.append(f"{'solved' if r.valid else r.outcome} {r.time_s:.1f} s"
                         + (f", cost {r.cost}" if r.valid and r.cost is not None else ""))
        print(f"| {suite_name} | {task_id} | {cells[0]} | {cells[1]} | {pair[DEFAULT_PORTFOLIO].winner} |")


if __name__ == "__main__":
    main()
