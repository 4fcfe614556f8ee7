"""perf/load.py end to end, briefly: the real server on SQLite, both scenarios, low concurrency.

Timing targets are for the benchmark itself (perf/RESULTS.md); here only what must hold at any
speed: no errors, every plan job created ends final and is in the database, every request did
what it was asked (problems solved, plans found), and the pollers got 304s for unchanged jobs.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT.parent / "shared" / "bench"

pytestmark = pytest.mark.skipif(not (BENCH / "llmp" / "blocksworld").is_dir(),
                                reason="no shared benchmark data")


def run_load(*args: str) -> dict[str, Any]:
    done = subprocess.run(
        [sys.executable, str(ROOT / "perf" / "load.py"), *args, "--json"],
        cwd=ROOT, capture_output=True, text=True, timeout=100,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    report: dict[str, Any] = json.loads(done.stdout)
    return report


@pytest.mark.timeout(110)
def test_short_load_has_no_errors_and_loses_no_jobs() -> None:
    report = run_load("--duration", "2.5", "--concurrency", "2", "--pollers", "1",
                      "--llm-delay", "0.05", "--raw-duration", "1")
    assert report["backend"] == "sqlite"
    solve, plans = report["scenarios"]["solve"], report["scenarios"]["plans"]

    for scenario in (solve, plans):
        assert scenario["errors"] == 0, scenario["error_examples"]
        assert scenario["ok"] > 0
        assert scenario["not_succeeded"] == 0
        assert scenario["latency_ms"]["p50"] is not None
        assert scenario["overhead_ms"]["p50"] is not None

    assert solve["jobs"]["created"] == 0 and solve["jobs"]["new_rows"] == 0
    jobs = plans["jobs"]
    assert jobs["created"] == plans["ok"] > 0
    assert jobs["lost"] == 0
    assert jobs["final_states"] == {"succeeded": jobs["created"]}
    assert jobs["new_rows"] == jobs["created"] and jobs["rows_match"]

    polls = plans["pollers"]
    assert polls["errors"] == 0
    assert polls["statuses"].get("304", 0) > 0  # If-None-Match on a final job answers 304

    raw = report["raw"]
    assert raw["runs"] > 0 and raw["unsolved"] == 0
    assert report["solve_vs_raw"] > 0
    assert report["targets"]["zero_errors"]["met"] and report["targets"]["zero_lost_jobs"]["met"]
