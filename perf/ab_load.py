"""Compare the service overhead of two checkouts in one interleaved run of the load test.

Runs each checkout's own load test (``perf/load.py``, or ``perf/load.py`` in older trees) with
the same arguments, alternating A, B, A, B, ... so that both see the same machine noise, and
prints the median over rounds of each scenario's overhead p50 and throughput. A checkout is a
folder holding the project, e.g. a ``git worktree add /tmp/base <rev>`` of the baseline.

    python perf/ab_load.py /tmp/base . --rounds 3 -- --concurrency 2 --pollers 0 --duration 10
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

SCENARIOS = ("solve", "plans")


def load_script(root: Path) -> Path:
    for candidate in (root / "perf" / "load.py", root / "bench" / "load.py"):
        if candidate.is_file():
            return candidate
    raise SystemExit(f"{root}: no perf/load.py or perf/load.py")


def one_run(root: Path, load_args: Sequence[str]) -> dict[str, Any]:
    env = {**os.environ, "PYTHONPATH": str(root)}
    done = subprocess.run([sys.executable, str(load_script(root)), "--json", *load_args],
                          cwd=root, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{root}: the load test failed ({done.returncode}):\n{done.stderr[-4000:]}")
    report: dict[str, Any] = json.loads(done.stdout)
    return report


def summary(reports: Sequence[dict[str, Any]]) -> dict[str, dict[str, float | None]]:
    """Per scenario: median over rounds of overhead p50 (ms), throughput (req/s) and errors."""
    out: dict[str, dict[str, float | None]] = {}
    for name in SCENARIOS:
        runs = [r["scenarios"][name] for r in reports if name in r.get("scenarios", {})]
        if not runs:
            continue
        overheads = [s["overhead_ms"]["p50"] for s in runs if s.get("overhead_ms")]
        out[name] = {
            "overhead_p50_ms": round(statistics.median(overheads), 2) if overheads else None,
            "throughput_per_s": round(statistics.median(s["throughput_per_s"] or 0 for s in runs), 2),
            "errors": float(sum(s["errors"] for s in runs)),
        }
    return out


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", type=Path, help="the baseline checkout")
    p.add_argument("b", type=Path, help="the checkout to compare with it")
    p.add_argument("--rounds", type=int, default=3, help="runs of each checkout, interleaved")
    given = list(sys.argv[1:] if argv is None else argv)
    split = given.index("--") if "--" in given else len(given)
    args = p.parse_args(given[:split])  # after "--": the load test's own arguments
    if args.rounds < 1:
        p.error("--rounds must be >= 1")
    load_args = given[split + 1:]
    roots = (args.a.resolve(), args.b.resolve())
    reports: dict[Path, list[dict[str, Any]]] = {root: [] for root in roots}
    for round_no in range(args.rounds):
        for root in roots:
            print(f"round {round_no + 1}/{args.rounds}: {root}", file=sys.stderr)
            reports[root].append(one_run(root, load_args))
    result: dict[str, Any] = {str(root): summary(runs) for root, runs in reports.items()}
    result["command"] = " ".join([Path(sys.argv[0]).name, *given])
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
