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


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    trace = tmp_path_factory.mktemp("trace")
    return run_load("--duration", "2.5", "--concurrency", "2", "--pollers", "1",
                    "--llm-delay", "0.05", "--raw-duration", "1", "--trace", str(trace))


@pytest.mark.timeout(110)
def test_short_load_has_no_errors_and_loses_no_jobs(report: dict[str, Any]) -> None:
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


def test_the_phase_trace_times_every_step_of_every_plans_request(report: dict[str, Any]) -> None:
    phases = report["phases"]
    assert phases["missing_steps"] == []  # a renamed step would leave the trace blind to it
    assert phases["requests"] == report["scenarios"]["plans"]["ok"] > 0
    pairs = {(p["from"], p["to"]) for p in phases["phases"]}
    marks = {mark for pair in pairs for mark in pair}
    for step in ("check_extraction", "ground_extraction", "solve_with", "validate_texts",
                 "_settle_step_by_step", "_post_once", "_create_job"):
        assert {f"{step}>", f"{step}<"} <= marks, step
    assert ("request>", "run_fast>") in pairs and ("response>", "request<") in pairs
    for value in ("server_share_p50_ms", "llm_call_beyond_delay_p50_ms",
                  "solve_beyond_planner_p50_ms"):
        assert phases[value] is not None and phases[value] > 0, value
