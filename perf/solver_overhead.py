"""Measure ``app.planning.downward.solve`` against Fast Downward's own driver on the same small problems.

Both run lama-first on each problem of each suite, alternating which goes first, ``--repeat``
times, on this machine in this one run. ``solve`` is timed as the service calls it (texts in,
result out: temp dir, both components, limits, plan parsing); the driver as
``python fast-downward.py --alias lama-first DOMAIN PROBLEM`` in a fresh directory, plus reading
its ``sas_plan``. The plans of the two must be identical (same translator, same search string).

    python perf/solver_overhead.py [--repeat N] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.planning import Outcome, solve
from app.planning.downward.solve import planner_paths, planner_version

# The shared benchmark data sits next to the checkout (see ../shared/bench/README.md).
BENCH = Path(__file__).resolve().parents[2] / "shared" / "bench"
SUITES = {
    "blocksworld": BENCH / "llmp" / "blocksworld",
    "grippers": BENCH / "llmp" / "grippers",
    "visitall": BENCH / "visitall",
}
PROBLEMS = tuple(f"p{i:02d}" for i in range(1, 11))
CONFIG = "lama-first"
# Generous: these problems solve in well under a second; a limit is there only so that a
# broken run cannot hang the benchmark.
DRIVER_TIMEOUT_S = 60


@dataclass
class Problem:
    suite: str
    name: str
    domain: Path
    problem: Path
    ours_s: list[float] = field(default_factory=list)
    driver_s: list[float] = field(default_factory=list)
    ours_plan: tuple[str, ...] | None = None
    driver_plan: tuple[str, ...] | None = None
    ours_cost: int | None = None
    driver_cost: int | None = None
    notes: list[str] = field(default_factory=list)


def _read_plan(text: str) -> tuple[tuple[str, ...], int | None]:
    steps = tuple(
        " ".join(line.lower().split())
        for line in text.splitlines()
        if line.strip() and not line.startswith(";")
    )
    costs = [line for line in text.splitlines() if line.startswith("; cost =")]
    return steps, int(costs[-1].split()[3]) if costs else None


def _run_ours(item: Problem) -> None:
    domain, problem = item.domain.read_text(), item.problem.read_text()
    started = time.perf_counter()
    result = solve(domain, problem, config=CONFIG)
    item.ours_s.append(time.perf_counter() - started)
    if result.outcome is not Outcome.SOLVED:
        item.notes.append(f"ours: {result.outcome}: {result.message}")
    elif item.ours_plan is None:
        item.ours_plan, item.ours_cost = result.plan, result.cost
    elif item.ours_plan != result.plan:
        item.notes.append("ours: the plan differs between repetitions")


def _run_driver(item: Problem, driver: Path) -> None:
    with tempfile.TemporaryDirectory(prefix="duplex-bench-") as tmp:
        command = [sys.executable, str(driver), "--alias", CONFIG, str(item.domain),
                   str(item.problem)]
        started = time.perf_counter()
        done = subprocess.run(command, cwd=tmp, capture_output=True, timeout=DRIVER_TIMEOUT_S)
        plan_file = Path(tmp) / "sas_plan"
        plan_text = plan_file.read_text() if plan_file.is_file() else None
        item.driver_s.append(time.perf_counter() - started)
    if done.returncode != 0 or plan_text is None:
        found = "a plan file" if plan_text is not None else "no plan file"
        item.notes.append(f"driver: exit code {done.returncode}, {found}")
        return
    plan, cost = _read_plan(plan_text)
    if item.driver_plan is None:
        item.driver_plan, item.driver_cost = plan, cost
    elif item.driver_plan != plan:
        item.notes.append("driver: the plan differs between repetitions")


def _differences(item: Problem) -> list[str]:
    found = list(item.notes)
    if item.ours_plan is not None and item.driver_plan is not None:
        if item.ours_plan != item.driver_plan:
            found.append(
                f"plans differ: ours {len(item.ours_plan)} steps, driver "
                f"{len(item.driver_plan)} steps"
            )
        if item.ours_cost != item.driver_cost:
            found.append(f"costs differ: ours {item.ours_cost}, driver {item.driver_cost}")
    return found


@dataclass(frozen=True)
class Summary:
    """Totals are the wall time of one pass over the problems, averaged over the repetitions."""

    problems: int
    ours_total_s: float
    driver_total_s: float
    ratio: float
    overhead_pct: float
    ours_median_call_s: float
    driver_median_call_s: float
    identical_plans: int


def _summary(items: list[Problem], repeat: int) -> Summary:
    ours = sum(sum(i.ours_s) for i in items) / repeat
    driver = sum(sum(i.driver_s) for i in items) / repeat
    return Summary(
        problems=len(items),
        ours_total_s=round(ours, 4),
        driver_total_s=round(driver, 4),
        ratio=round(ours / driver, 4),
        overhead_pct=round(100 * (ours - driver) / driver, 1),
        ours_median_call_s=round(statistics.median(t for i in items for t in i.ours_s), 4),
        driver_median_call_s=round(statistics.median(t for i in items for t in i.driver_s), 4),
        identical_plans=sum(
            1 for i in items if i.ours_plan is not None and i.ours_plan == i.driver_plan
        ),
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--repeat", type=int, default=5, help="passes over all problems")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    if not BENCH.is_dir():
        parser.error(f"benchmark data not found at {BENCH}")
    paths = planner_paths()
    items = [
        Problem(suite, name, folder / "domain.pddl", folder / f"{name}.pddl")
        for suite, folder in SUITES.items()
        for name in PROBLEMS
        if (folder / f"{name}.pddl").is_file()
    ]
    # One untimed warm-up of each, so that neither side pays for a cold disk cache.
    _run_ours(items[0])
    _run_driver(items[0], paths.driver_script)
    items[0].ours_s.clear()
    items[0].driver_s.clear()
    for rep in range(args.repeat):
        for index, item in enumerate(items):
            if (rep + index) % 2 == 0:
                _run_ours(item)
                _run_driver(item, paths.driver_script)
            else:
                _run_driver(item, paths.driver_script)
                _run_ours(item)
    suites = {
        suite: _summary([i for i in items if i.suite == suite], args.repeat) for suite in SUITES
    }
    total = _summary(items, args.repeat)
    differences = {f"{i.suite}/{i.name}": d for i in items if (d := _differences(i))}
    if args.json:
        print(json.dumps({
            "planner": planner_version(),
            "config": CONFIG,
            "repeat": args.repeat,
            "suites": {name: asdict(row) for name, row in suites.items()},
            "total": asdict(total),
            "differences": differences,
        }, indent=2))
        return 0
    print(f"{planner_version()}, {CONFIG}, {args.repeat} repetitions, alternating order")
    print(f"{'suite':<12} {'n':>3} {'ours s':>9} {'driver s':>9} {'ratio':>7} {'overhead':>9}"
          f" {'same plans':>10}")
    for name, row in {**suites, "total": total}.items():
        print(f"{name:<12} {row.problems:>3} {row.ours_total_s:>9.3f} {row.driver_total_s:>9.3f}"
              f" {row.ratio:>7.3f} {row.overhead_pct:>8.1f}% {row.identical_plans:>7}/"
              f"{row.problems}")
    if differences:
        print("differences:")
        for key, found in differences.items():
            print(f"  {key}: {'; '.join(found)}")
    else:
        print("plans and costs identical on every problem")
    return 0


if __name__ == "__main__":
    sys.exit(main())
