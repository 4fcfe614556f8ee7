"""The fast path alone with a model that answers every task right: no false failure allowed.

Scripts ``tests/fakes/fake_llm.py`` to answer each task of the given suites with its ground truth
(less what the task's observation already states: a model answers only the text), and runs
``duplex bench --system fast`` on them with no slow model. A task that fails there is a false
failure: the service refused a correct reading (a goal that already holds is answered with the
empty plan when the offline reader confirms it). Prints the counts, and the failures with their
reasons.

    python perf/ground_truth_fast.py [SUITE ...] [--time-limit 20] [--json]

Without SUITE: the twelve shared suites under ../shared/bench.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.benchmark.command import resolve_spec  # noqa: E402
from app.benchmark.suite import load_suite  # noqa: E402
from app.benchmark.systems import ground_truth_text  # noqa: E402
from app.config import BUILTIN_DOMAINS_DIR  # noqa: E402
from app.pipeline.observation import read_observation  # noqa: E402
from app.planning.domains.library import load_library  # noqa: E402
from app.planning.model.extraction import Extraction  # noqa: E402
from app.planning.model.pddl import parse_task  # noqa: E402

BENCH = ROOT.parent / "shared" / "bench"
SHARED = [*(BENCH / "llmp" / d for d in ("barman", "blocksworld", "floortile", "grippers",
                                          "storage", "termes", "tyreworld")),
          BENCH / "visitall", *(BENCH / "delta" / d for d in ("pc", "clean", "dining", "office"))]


def answers(suites: Sequence[Path]) -> list[tuple[str, dict[str, Any]]]:
    """(task text, the extraction a perfect model gives for it), for every task."""
    library = load_library(BUILTIN_DOMAINS_DIR, validate=False)
    found = []
    for path in suites:
        suite = load_suite(path)
        spec = resolve_spec(library, suite, None)
        for task in suite.tasks:
            truth = Extraction.from_problem(
                parse_task(suite.domain_text, ground_truth_text(suite, task)).problem)
            known = read_observation(spec, task.observation).facts
            if known is not None:
                seen, facts = {o.name for o in known.objects}, set(known.init)
                truth = Extraction(tuple(o for o in truth.objects if o.name not in seen),
                                   tuple(f for f in truth.init if f not in facts), truth.goal)
            found.append((task.text.strip(), truth.to_json()))
    return found


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("suites", nargs="*", type=Path)
    p.add_argument("--time-limit", type=float, default=20.0, help="planner seconds per task")
    p.add_argument("--json", action="store_true", help="print the bench report as JSON")
    args = p.parse_args(argv)
    suites = [s for s in (args.suites or SHARED) if s.is_dir()]
    if not suites:
        p.error("no suite folder found")
    # The longest text first: the fake answers the first rule whose text the prompt contains.
    rules = [{"match": text, "answer": {"json": extraction}}
             for text, extraction in sorted(answers(suites), key=lambda a: -len(a[0]))]
    with tempfile.TemporaryDirectory(prefix="duplex-gt-fast-") as tmp:
        script = Path(tmp) / "script.json"
        script.write_text(json.dumps({"rules": rules}), encoding="utf-8")
        fake = subprocess.Popen([sys.executable, str(ROOT / "tests" / "fakes" / "fake_llm.py"),
                                 "--port", "0", "--script", str(script), "--max-recorded", "10"],
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        try:
            assert fake.stdout is not None
            line = fake.stdout.readline().decode().strip()
            if not line.startswith("listening on "):
                raise SystemExit(f"the fake LLM did not start: {line!r}")
            env = {k: v for k, v in os.environ.items() if not k.startswith("DUPLEX_SLOW_LLM")}
            env |= {"DUPLEX_FAST_LLM_BASE_URL": line.removeprefix("listening on "),
                    "DUPLEX_FAST_LLM_MODEL": "ground-truth", "PYTHONPATH": str(ROOT)}
            done = subprocess.run(
                [sys.executable, "-m", "app.cli", "bench", *map(str, suites), "--system", "fast",
                 "--time-limit", str(args.time_limit), "--json"],
                cwd=ROOT, env=env, capture_output=True, text=True, check=False)
        finally:
            fake.terminate()
            fake.wait(timeout=10)
    if done.returncode != 0:
        raise SystemExit(f"duplex bench failed ({done.returncode}):\n{done.stderr[-4000:]}")
    reports = json.loads(done.stdout)
    reports = reports if isinstance(reports, list) else [reports]
    if args.json:
        print(json.dumps(reports, indent=2))
        return 0
    totals = {"tasks": 0, "solved": 0, "false_failures": 0, "wrong_successes": 0,
              "corroborated_successes": 0}
    for report in reports:
        for key, field in (("tasks", "total"), ("solved", "solved"),
                           ("false_failures", "false_failures"),
                           ("wrong_successes", "wrong_successes"),
                           ("corroborated_successes", "corroborated_successes")):
            totals[key] += int(report.get(field) or 0)
        for problem in report["problems"]:
            if problem["status"] != "solved":
                print(f"{report['suite']}/{problem['id']}: {problem['status']}: "
                      f"{(problem.get('message') or '')[:160]}")
    print(json.dumps(totals))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
