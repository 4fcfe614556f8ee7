"""Two blocksworld tasks of the built-in domain on which the first plan is not optimal (the plan
quality tests; no tests here). Random towers, drawn by hand once and measured here with Fast
Downward 26.x: lama-first's first plan against seq-opt-lmcut's."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOMAIN = (ROOT / "domains" / "blocksworld" / "domain.pddl").read_text(encoding="utf-8")

SMALL = """
(define (problem bw-7) (:domain blocksworld)
 (:objects b1 b2 b3 b4 b5 b6 b7)
 (:init (arm-empty) (on-table b6) (on b7 b6) (on b5 b7) (clear b5) (on-table b1) (clear b1)
        (on-table b4) (on b2 b4) (on b3 b2) (clear b3))
 (:goal (and (on b5 b3) (on b6 b4) (on b1 b6) (on b2 b1))))
"""
SMALL_FIRST_COST, SMALL_OPTIMAL_COST = 24, 14
"""lama-first's 24 steps in 0.05 s; LM-cut A* proves 14 in 0.05 s (0.3 s with both translations)."""

LARGE = """
(define (problem bw-14) (:domain blocksworld)
 (:objects b1 b2 b3 b4 b5 b6 b7 b8 b9 b10 b11 b12 b13 b14)
 (:init (arm-empty) (on-table b14) (clear b14) (on-table b11) (on b1 b11) (on b13 b1)
        (on b7 b13) (on b6 b7) (on b4 b6) (on b9 b4) (clear b9) (on-table b8) (on b12 b8)
        (on b5 b12) (on b2 b5) (clear b2) (on-table b10) (clear b10) (on-table b3) (clear b3))
 (:goal (and (on b13 b3) (on b11 b13) (on b9 b11) (on b14 b9) (on b7 b14) (on b8 b7) (on b6 b1)
             (on b2 b6) (on b10 b2) (on b4 b10) (on b12 b4))))
"""
LARGE_FIRST_COST = 66
"""lama-first's 66 steps in 0.1 s; LM-cut A* proves nothing in 8 s (its f-bound reaches 30 in 2 s
from an initial value of 24)."""
LARGE_INITIAL_BOUND = 24


def said(problem: str) -> str:
    """The task of a blocksworld ``problem`` in the words the offline reader reads (as in
    ../shared/bench/llmp/blocksworld/*.nl): its state, then its goal."""
    init, goal = problem.split("(:goal", 1)
    objects = re.search(r"\(:objects ([^)]*)\)", problem)
    assert objects is not None
    lines = [f"You have {len(objects.group(1).split())} blocks."]

    def facts(text: str) -> list[list[str]]:
        return [m.split() for m in re.findall(r"\(([a-z-]+(?: b\d+)*)\)", text)]

    for fact in facts(init.split("(:init", 1)[1]):
        lines.append({"on": lambda a: f"{a[0]} is on top of {a[1]}.",
                      "on-table": lambda a: f"{a[0]} is on the table.",
                      "clear": lambda a: f"{a[0]} is clear.",
                      "arm-empty": lambda a: "Your arm is empty."}[fact[0]](fact[1:]))
    lines.append("Your goal is to move the blocks.")
    lines += [f"{a} should be on top of {b}." for _, a, b in facts(goal)]
    return "\n".join(lines) + "\n"


SMALL_TASK = said(SMALL)
LARGE_TASK = said(LARGE)
