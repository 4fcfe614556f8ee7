"""``duplex bench --system diagnose``: do the Level-3 diagnostics point at a fact left out?

For each ground truth of a suite, one initial fact at a time is deleted (all of them, or a
seeded sample); a case counts when the problem becomes unsolvable: the goal is out of reach even
ignoring delete effects (the translator's own test, a proof), or the planner proves it within
the time limit (a timeout is reported as unknown, never counted). For each case: do the
diagnostics *name* the deleted fact's predicate (in a message, subject or suggestion), and does
a ``suggest`` list contain the deleted fact itself.
"""

from __future__ import annotations

import json
import random
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from app.benchmark.suite import Suite, SuiteTask, load_suite
from app.benchmark.systems import ground_truth_text
from app.planning.diagnose import diagnose_unsolved, goal_relaxed_reachable
from app.planning.downward import Outcome, SolverLimits, solve
from app.planning.model.diagnostics import Diagnostic
from app.planning.model.pddl import Atom, parse_task

DIAGNOSE = "diagnose"
DIAGNOSIS_MD = "diagnosis.md"
DIAGNOSIS_JSON = "diagnosis.json"
DEFAULT_SAMPLE = 60
"""Deletions tried per suite (seeded); 0 tries every initial fact of every ground truth."""
SEED = 19


class Verdict(StrEnum):
    RELAXED_UNREACHABLE = "relaxed_unreachable"
    PROVEN_UNSOLVABLE = "proven_unsolvable"
    SOLVABLE = "solvable"
    UNKNOWN = "unknown"
    """The planner ran out of time or failed: the case is left out of the rates."""


UNSOLVABLE = frozenset({Verdict.RELAXED_UNREACHABLE, Verdict.PROVEN_UNSOLVABLE})


@dataclass(frozen=True)
class DeletionCase:
    task: str
    fact: str
    verdict: Verdict
    named: bool = False
    """Some diagnostic mentions the deleted fact's predicate."""
    suggested: bool = False
    """Some diagnostic suggests adding the deleted fact itself."""
    codes: tuple[str, ...] = ()
    diagnose_s: float = 0.0

    def to_json(self) -> dict[str, Any]:
        return {"task": self.task, "fact": self.fact, "verdict": str(self.verdict),
                "named": self.named, "suggested": self.suggested, "codes": list(self.codes),
                "diagnose_s": round(self.diagnose_s, 4)}


@dataclass(frozen=True)
class DiagnosisReport:
    suite: str
    cases: tuple[DeletionCase, ...]

    @property
    def unsolvable(self) -> tuple[DeletionCase, ...]:
        return tuple(c for c in self.cases if c.verdict in UNSOLVABLE)

    def count(self, verdict: Verdict) -> int:
        return sum(1 for c in self.cases if c.verdict is verdict)

    def rate(self, which: str) -> float | None:
        kept = self.unsolvable
        return sum(1 for c in kept if getattr(c, which)) / len(kept) if kept else None

    def to_json(self) -> dict[str, Any]:
        kept = self.unsolvable
        return {
            "suite": self.suite, "system": DIAGNOSE, "tried": len(self.cases),
            "unsolvable": len(kept), "unknown": self.count(Verdict.UNKNOWN),
            "named": sum(c.named for c in kept), "suggested": sum(c.suggested for c in kept),
            "named_rate": self.rate("named"), "suggested_rate": self.rate("suggested"),
            "max_diagnose_s": round(max((c.diagnose_s for c in kept), default=0.0), 4),
            "cases": [c.to_json() for c in self.cases],
        }


def deletions(suite: Suite, sample: int, seed: int = SEED) -> list[tuple[SuiteTask, Atom]]:
    """Every (ground truth, initial fact) pair of the suite, or a seeded sample of ``sample``."""
    pairs = [(task, atom) for task in suite.tasks
             for atom in dict.fromkeys(parse_task(suite.domain_text,
                                                  ground_truth_text(suite, task)).problem.init)]
    if 0 < sample < len(pairs):
        pairs = sorted(random.Random(seed).sample(pairs, sample),
                       key=lambda pair: (pair[0].id, str(pair[1])))
    return pairs


def without_fact(problem_text: str, atom: Atom) -> str:
    """The problem text with every occurrence of ``atom`` deleted from its ``(:init`` section."""
    lower = problem_text.lower()
    start = lower.index("(:init")
    depth, end = 0, start
    for end in range(start, len(problem_text)):
        depth += {"(": 1, ")": -1}.get(problem_text[end], 0)
        if depth == 0:
            break
    words = r"\s+".join(re.escape(w) for w in (atom.predicate, *atom.args))
    section = re.sub(rf"\(\s*{words}\s*\)", " ", problem_text[start:end], flags=re.IGNORECASE)
    return problem_text[:start] + section + problem_text[end:]


def names_predicate(diagnostics: Sequence[Diagnostic], predicate: str) -> bool:
    mention = re.compile(rf"\(\s*{re.escape(predicate)}[\s)]", re.IGNORECASE)
    return any(mention.search(text)
               for d in diagnostics for text in (d.message, *d.subject, *d.suggest))


def _case(suite: Suite, task: SuiteTask, atom: Atom, limits: SolverLimits) -> DeletionCase:
    text = without_fact(ground_truth_text(suite, task), atom)
    parsed = parse_task(suite.domain_text, text)
    if atom in parsed.problem.init:
        raise ValueError(f"{suite.name} {task.id}: could not delete {atom} from the text")
    if goal_relaxed_reachable(parsed):
        outcome = solve(suite.domain_text, text, limits=limits).outcome
        verdict = {Outcome.SOLVED: Verdict.SOLVABLE,
                   Outcome.UNSOLVABLE: Verdict.PROVEN_UNSOLVABLE}.get(outcome, Verdict.UNKNOWN)
    else:
        verdict = Verdict.RELAXED_UNREACHABLE
    if verdict not in UNSOLVABLE:
        return DeletionCase(task.id, str(atom), verdict)
    started = time.perf_counter()
    found = diagnose_unsolved(parsed)
    elapsed = time.perf_counter() - started
    return DeletionCase(
        task.id, str(atom), verdict, named=names_predicate(found, atom.predicate),
        suggested=any(str(atom) in d.suggest for d in found),
        codes=tuple(d.code for d in found), diagnose_s=elapsed)


def diagnose_suite(path: Path, *, limits: SolverLimits, sample: int = DEFAULT_SAMPLE,
                   seed: int = SEED) -> DiagnosisReport:
    suite = load_suite(path)
    cases = [_case(suite, task, atom, limits) for task, atom in deletions(suite, sample, seed)]
    return DiagnosisReport(suite.name, tuple(cases))


def _percent(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.0f} %"


def markdown(reports: Sequence[DiagnosisReport]) -> str:
    lines = ["| suite | deletions tried | unsolvable | unknown | named | suggested fact "
             "| slowest diagnosis |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for r in reports:
        data = r.to_json()
        lines.append(
            f"| {r.suite} | {data['tried']} | {data['unsolvable']} | {data['unknown']} "
            f"| {data['named']}/{data['unsolvable']} ({_percent(data['named_rate'])}) "
            f"| {data['suggested']}/{data['unsolvable']} ({_percent(data['suggested_rate'])}) "
            f"| {data['max_diagnose_s']:.2f} s |")
    return "\n".join(lines) + "\n"


def run_diagnosis(suites: Sequence[Path], *, limits: SolverLimits, out: Path | None,
                  sample: int = DEFAULT_SAMPLE) -> tuple[Any, str]:
    """Run the diagnostics benchmark on each suite under ``limits``; return (the --json data,
    the table)."""
    reports = [diagnose_suite(path, limits=limits, sample=sample) for path in suites]
    data = [r.to_json() for r in reports]
    text = markdown(reports)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / DIAGNOSIS_MD).write_text(text, encoding="utf-8")
        (out / DIAGNOSIS_JSON).write_text(json.dumps(data, indent=2), encoding="utf-8")
    return data, text.rstrip("\n")
