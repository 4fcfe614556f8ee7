"""How many domains of a folder of IPC domains register from their PDDL alone (issue 26).

For each ``SUITE/<name>/`` (``domain.pddl``, or ``p01-domain.pddl`` where each problem brings
its own): the glossary is drafted as ``POST /v1/domains`` drafts it and the domain goes through
the loader's validation (``load_domain`` + ``validate_spec``), twice: from the PDDL alone (no
worked example), and with ``p01.pddl`` as the example problem (its example must then pass
Level 1, solve and validate). Then the example's text, said in the drafted templates, is read
back with the offline rules: "reads" when the facts (and numeric values) read are the problem's.

    .venv/bin/python perf/draft_registration.py [SUITE] [--json]

SUITE defaults to ../shared/bench/ipc-classical. Prints one line a domain and the totals.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from app.planning import PlanningError, extract_with_rules
from app.planning.domains import validate_spec
from app.planning.draft import draft_domain

ROOT = Path(__file__).resolve().parents[1]


def _domain_file(folder: Path) -> Path:
    single = folder / "domain.pddl"
    return single if single.is_file() else folder / "p01-domain.pddl"


def _attempt(pddl: str, problem: str | None) -> tuple[str, Any]:
    """("ok", spec) or ("fail", the reason), drafting and validating as the API does."""
    try:
        _text, spec = draft_domain(pddl, example_problem=problem)
        validate_spec(spec)
    except PlanningError as exc:
        return "fail", f"{type(exc).__name__}: {exc}"
    return "ok", spec


def _measure(folder: Path) -> dict[str, Any]:
    started = time.monotonic()
    pddl = _domain_file(folder).read_text(encoding="utf-8")
    bare, bare_why = _attempt(pddl, None)
    example_file = folder / "p01.pddl"
    problem = example_file.read_text(encoding="utf-8") if example_file.is_file() else None
    shown, spec = _attempt(pddl, problem) if problem is not None else ("fail", "no p01.pddl")
    reads: bool | None = None
    if shown == "ok":
        read = extract_with_rules(spec, spec.example_task).extraction
        example = spec.example_extraction
        reads = (set(read.init) == set(example.init) and set(read.goal) == set(example.goal)
                 and set(read.numbers) == set(example.numbers))
    return {
        "domain": folder.name,
        "registers": bare == "ok",
        "registers_with_example": shown == "ok",
        "example_reads_back": reads,
        "reason": None if bare == "ok" else bare_why,
        "example_reason": None if shown == "ok" else spec,
        "time_s": round(time.monotonic() - started, 2),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("suite", nargs="?", default=str(ROOT.parent / "shared" / "bench" /
                                                         "ipc-classical"))
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    folders = sorted(p for p in Path(args.suite).iterdir() if _domain_file(p).is_file())
    rows = [_measure(folder) for folder in folders]
    totals = {key: sum(1 for r in rows if r[key]) for key in
              ("registers", "registers_with_example", "example_reads_back")}
    if args.json:
        print(json.dumps({"suite": args.suite, "domains": len(rows), **totals, "rows": rows},
                         indent=2))
        return 0
    for row in rows:
        marks = ("ok" if row["registers"] else "FAIL",
                 "ok" if row["registers_with_example"] else "FAIL",
                 {True: "reads", False: "misread", None: "-"}[row["example_reads_back"]])
        why = row["reason"] or row["example_reason"] or ""
        print(f"{row['domain']:28} {marks[0]:5} {marks[1]:5} {marks[2]:8} {row['time_s']:6.2f} s"
              + (f"  {why[:200]}" if why else ""))
    print(f"{len(rows)} domains: {totals['registers']} register from the PDDL alone, "
          f"{totals['registers_with_example']} with p01 as the worked example, "
          f"{totals['example_reads_back']} of those examples read back by the rules",
          file=sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
