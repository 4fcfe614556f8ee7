"""Where a ``POST /v1/plans`` spends its time inside the server: the phase trace's report.

``perf/load.py --trace DIR`` starts the server with ``perf/phase_trace`` on its ``PYTHONPATH``
(see its ``sitecustomize``), which writes one line per request to ``DIR/plans.jsonl``. Here the
lines become, per consecutive pair of marks (``check_extraction>`` to ``check_extraction<`` is
the check itself, ``evaluate_extraction<`` to ``run_planner_step<`` the hop back to the event
loop), the median milliseconds over the requests, in the order a request meets them; and the
server's own share of a request, as the load test's overhead counts it: from its arrival to the
end of its handling, less the fake model's delay and the planner time the solve reports.

    python perf/phases.py DIR/plans.jsonl --llm-delay 0.2
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import statistics
import sys
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

FOLDER = Path(__file__).resolve().parent / "phase_trace"
FILE_NAME = "plans.jsonl"


def trace_env(env: dict[str, str], folder: Path) -> dict[str, str]:
    """``env`` for a server that traces its plans requests into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / FILE_NAME).unlink(missing_ok=True)
    path = os.pathsep.join(p for p in (str(FOLDER), env.get("PYTHONPATH", "")) if p)
    return {**env, "PYTHONPATH": path, "DUPLEX_PHASE_TRACE": str(folder / FILE_NAME)}


def phase_report(lines: Sequence[dict[str, Any]], llm_delay_s: float) -> dict[str, Any]:
    """The medians of the traced requests (see the module's docstring)."""
    missing = sorted({name for line in lines for name in line.get("missing", ())})
    requests = [line for line in lines if "marks" in line]
    gaps: dict[str, list[float]] = defaultdict(list)
    starts: dict[str, list[float]] = defaultdict(list)
    own: list[float] = []
    beyond: dict[str, list[float]] = defaultdict(list)
    for request in requests:
        marks = request["marks"]
        for (a, at), (b, bt) in itertools.pairwise(marks):
            gaps[f"{a} {b}"].append(bt - at)
            starts[f"{a} {b}"].append(at)
        when = dict(marks)  # a step met twice (a retried LLM call): its last time
        if "_post_once>" in when and "_post_once<" in when:
            beyond["llm_call"].append(when["_post_once<"] - when["_post_once>"] - llm_delay_s * 1000)
        planner = request.get("planner_ms")
        if planner is not None:
            own.append(marks[-1][1] - llm_delay_s * 1000 - planner)
            if "solve_with>" in when and "solve_with<" in when:
                beyond["solve"].append(when["solve_with<"] - when["solve_with>"] - planner)
    order = sorted(gaps, key=lambda k: statistics.median(starts[k]))
    return {
        "requests": len(requests),
        "missing_steps": missing,
        "server_share_p50_ms": round(statistics.median(own), 2) if own else None,
        "llm_call_beyond_delay_p50_ms": _median(beyond["llm_call"]),
        "solve_beyond_planner_p50_ms": _median(beyond["solve"]),
        "phases": [{"from": key.split(" ")[0], "to": key.split(" ")[1], "count": len(gaps[key]),
                    "p50_ms": round(statistics.median(gaps[key]), 3)} for key in order],
    }


def _median(values: Sequence[float]) -> float | None:
    return round(statistics.median(values), 3) if values else None


def read_lines(path: Path) -> list[dict[str, Any]]:
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line]


def phase_table(report: dict[str, Any]) -> str:
    """The report as text: one line per phase, the server's share at the end."""
    lines = [f"phases of POST /v1/plans in the server ({report['requests']} requests, p50 ms):"]
    if report["missing_steps"]:
        lines.append("  not traced (no longer found): " + ", ".join(report["missing_steps"]))
    for phase in report["phases"]:
        lines.append(f"  {phase['p50_ms']:9.3f}  {phase['from']} -> {phase['to']}"
                     + ("" if phase["count"] == report["requests"] else f"  (n={phase['count']})"))
    lines.append(f"  of which: the LLM call beyond its delay {report['llm_call_beyond_delay_p50_ms']}, "
                 f"solve_with beyond the planner time {report['solve_beyond_planner_p50_ms']}")
    lines.append(f"  server share (arrival to end, less the LLM delay and the planner time): "
                 f"{report['server_share_p50_ms']}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    parser.add_argument("trace", type=Path, help="the plans.jsonl a traced server wrote")
    parser.add_argument("--llm-delay", type=float, default=0.2, help="the fake LLM's delay, s")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    lines = read_lines(args.trace)
    if not any("marks" in line for line in lines):
        print(f"{args.trace}: no traced request", file=sys.stderr)
        return 1
    report = phase_report(lines, args.llm_delay)
    print(json.dumps(report, indent=2) if args.json else phase_table(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
