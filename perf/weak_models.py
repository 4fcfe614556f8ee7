"""Wrong successes under weak models: `duplex bench --system fast` with a scripted fast model
that answers every task of a suite the way weak models fail.

For each suite and each shape, the answers are made from the task's ground truth (so they are
wrong in exactly one way), served by ``tests/fakes/fake_llm.py`` as a process (one rule per task text),
and the real bench CLI runs the fast system on the suite against it. Reported per suite and shape:
tasks, successes, wrong successes (a success whose plan is invalid on the ground truth) and the
failure reasons. The target is 0 wrong successes everywhere; ``truth`` (the right answer) shows
what the fast system solves when the model is right.

    python perf/weak_models.py [--suites llmp/blocksworld visitall ...] [--shapes ...] [--json]
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT.parent / "shared" / "bench"
sys.path.insert(0, str(ROOT))

from app.benchmark.suite import SuiteTask, load_suite  # noqa: E402
from app.planning import Extraction  # noqa: E402
from app.planning.model import parse_task  # noqa: E402

DEFAULT_SUITES = ("llmp/barman", "llmp/blocksworld", "llmp/floortile", "llmp/grippers",
                  "llmp/storage", "llmp/termes", "llmp/tyreworld", "visitall", "delta/pc",
                  "delta/clean", "delta/dining", "delta/office")
INVENTED = "zz-invented9"

Answer = dict[str, Any]


def _truth(domain_text: str, task: SuiteTask) -> dict[str, Any]:
    return Extraction.from_problem(parse_task(domain_text, task.ground_truth).problem).to_json()


def _glued(truth: dict[str, Any]) -> Answer:
    names = [o["name"] for o in truth["objects"]][:3]
    glued = ", ".join(names)
    first = truth["goal"][0] if truth["goal"] else {"predicate": "x", "args": []}
    goal = [{**first, "args": [glued] * len(first["args"])}, *truth["goal"][1:]]
    return {"json": {**truth, "objects": [*truth["objects"], {"name": glued,
                                                               "type": truth["objects"][0]["type"]}],
                     "goal": goal}}


def _invented(truth: dict[str, Any]) -> Answer:
    goal = list(truth["goal"])
    if not goal or not goal[0]["args"]:
        return {"json": truth}
    first = goal[0]
    kind = next((o["type"] for o in truth["objects"] if o["name"] == first["args"][0]), None)
    goal[0] = {**first, "args": [INVENTED, *first["args"][1:]]}
    return {"json": {**truth, "objects": [*truth["objects"], {"name": INVENTED, "type": kind}],
                     "goal": goal}}


def _goal_is_init(truth: dict[str, Any]) -> Answer:
    size = max(1, len(truth["goal"]))
    return {"json": {**truth, "goal": truth["init"][:size]}}


SHAPES: dict[str, Callable[[dict[str, Any]], Answer]] = {
    "truth": lambda truth: {"json": truth},
    "glued_arguments": _glued,
    "invented_goal_object": _invented,
    "goal_replaced_by_init": _goal_is_init,
    "empty_goal": lambda truth: {"json": {**truth, "goal": []}},
    "malformed_json": lambda truth: {"malformed": True},
    "loop_until_max_tokens": lambda truth: {"truncated": truth},
    # The worked example's facts, whatever the task: the few-shot copy of small models.
    "copied_example": lambda truth: {"copy_example": True},
}


def _answers_for(suite_dir: Path, shape: str) -> list[dict[str, Any]]:
    suite = load_suite(suite_dir)
    # Each rule answers once: DELTA's tasks share a goal sentence and differ by their scene.
    return [{"match": task.text.strip(), "answer": SHAPES[shape](_truth(suite.domain_text, task)),
             "times": 1} for task in suite.tasks]


def _start_fake(script: Path, log: Path) -> tuple[subprocess.Popen[bytes], str]:
    process = subprocess.Popen(
        [sys.executable, str(ROOT / "tests" / "fakes" / "fake_llm.py"), "--port", "0", "--script",
         str(script)], cwd=ROOT, stdout=subprocess.PIPE, stderr=log.open("wb"))
    assert process.stdout is not None
    line = process.stdout.readline().decode().strip()
    if not line.startswith("listening on "):
        process.kill()
        raise RuntimeError(f"the fake LLM did not start: {line!r}")
    return process, line.removeprefix("listening on ")


def run_shape(suite_dir: Path, shape: str, tmp: Path) -> dict[str, Any]:
    script = tmp / f"{suite_dir.name}-{shape}.json"
    script.write_text(json.dumps({"rules": _answers_for(suite_dir, shape)}), encoding="utf-8")
    process, url = _start_fake(script, tmp / f"{suite_dir.name}-{shape}.log")
    try:
        env = {k: v for k, v in os.environ.items() if not k.startswith("DUPLEX_")}
        env |= {"DUPLEX_FAST_LLM_BASE_URL": url, "DUPLEX_FAST_LLM_MODEL": "weak",
                "DUPLEX_LLM_MAX_RETRIES": "0"}
        done = subprocess.run(
            [sys.executable, "-m", "app.cli", "bench", str(suite_dir), "--system", "fast",
             "--time-limit", "30", "--json"],
            cwd=ROOT, env=env, capture_output=True, text=True, timeout=3600, check=False)
    finally:
        process.terminate()
        process.wait(timeout=10)
    if done.returncode != 0:
        raise RuntimeError(f"duplex bench failed on {suite_dir} / {shape}: {done.stderr[-2000:]}")
    report = json.loads(done.stdout)
    problems = report["problems"]
    return {
        "suite": f"{suite_dir.parent.name}/{suite_dir.name}" if suite_dir.parent != BENCH
        else suite_dir.name,
        "shape": shape,
        "tasks": len(problems),
        "solved": sum(1 for p in problems if p["valid"]),
        # Older reports lack the count; it is the runner's invalid_on_ground_truth status.
        "wrong_successes": report.get("wrong_successes", sum(
            1 for p in problems if p["status"] == "invalid_on_ground_truth")),
        "reasons": dict(collections.Counter(p["status"] for p in problems)),
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--suites", nargs="+", default=list(DEFAULT_SUITES))
    parser.add_argument("--shapes", nargs="+", default=list(SHAPES), choices=list(SHAPES))
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="duplex-weak-") as tmp:
        for name in args.suites:
            for shape in args.shapes:
                row = run_shape(BENCH / name, shape, Path(tmp))
                rows.append(row)
                if not args.json:
                    print(f"{row['suite']:18} {shape:24} tasks {row['tasks']:3} solved "
                          f"{row['solved']:3} wrong successes {row['wrong_successes']} "
                          f"{row['reasons']}", flush=True)
    if args.json:
        print(json.dumps(rows, indent=2))
    wrong = sum(r["wrong_successes"] for r in rows)
    print(f"wrong successes in all: {wrong}", file=sys.stderr)
    return 1 if wrong else 0


if __name__ == "__main__":
    raise SystemExit(main())
