"""What a solve's work dir costs outside the planner: make it, write the files a small solve
writes (two PDDL texts, the SAS text, the plan), remove it; on the temporary directory and on
``/dev/shm``, alternately, median and spread over rounds.

    python perf/work_dir_cost.py [--rounds 5] [--per-round 200]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.planning.downward.process_guard import RAM_DIR, work_dir  # noqa: E402

# Sizes of blocksworld p10 of perf/load.py's workload: domain, problem, output.sas, sas_plan.
FILES = {"domain.pddl": 1_500, "problem.pddl": 1_200, "output.sas": 30_000, "sas_plan": 400}


def one_round(root: Path, n: int) -> float:
    """The median ms of ``n`` work dirs made in ``root``."""
    tempfile.tempdir = str(root)  # an explicit temp dir: work_dir() uses it as it is
    times = []
    try:
        for _ in range(n):
            started = time.perf_counter()
            with work_dir() as work:
                for name, size in FILES.items():
                    (work / name).write_text("x" * size, encoding="utf-8")
            times.append(time.perf_counter() - started)
    finally:
        tempfile.tempdir = None
    return statistics.median(times) * 1000


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--per-round", type=int, default=200)
    args = p.parse_args()
    roots = {"tempdir": Path(tempfile.gettempdir()), "ram": RAM_DIR}
    got: dict[str, list[float]] = {k: [] for k in roots}
    for _ in range(args.rounds):
        for key, root in roots.items():
            got[key].append(one_round(root, args.per_round))
    for key, values in got.items():
        print(f"{key:8} {roots[key]}: median {statistics.median(values):.3f} ms "
              f"(rounds {min(values):.3f}-{max(values):.3f})")


if __name__ == "__main__":
    main()
