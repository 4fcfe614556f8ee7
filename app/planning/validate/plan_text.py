"""Read plans: Fast Downward ``sas_plan`` text or a list of step strings, into ground steps.

A plan is a sequence of ground actions ``(name arg ...)``. The planner writes one a line, with
``;`` comments (its last line is ``; cost = 4 (unit cost)``); clients send lists of steps with or
without the parentheses. Names are lower-cased, as the translator lower-cases the PDDL it reads,
so ``(PICK-UP B1)`` and ``pick-up b1`` name the same step.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

from app.planning.model.errors import PlanSyntaxError

# A name is what the translator's tokenizer would read as one token: no whitespace, no
# parentheses, no comment start. The translator also refuses non-ASCII text.
_NAME = r"[^\s();]+"
_STEP = re.compile(rf"\(\s*({_NAME}(?:\s+{_NAME})*)\s*\)")
_BARE_STEP = re.compile(rf"{_NAME}(?:\s+{_NAME})*")
_LINE_GAP = re.compile(r"\s*")

# Quoted back in error messages; a longer line is cut so a pasted essay stays readable.
_QUOTE_CHARS = 60


@dataclass(frozen=True)
class PlanStep:
    """One ground action of a plan, lower-cased."""

    name: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return "(" + " ".join((self.name, *self.args)) + ")"


def _quote(text: str) -> str:
    text = text.strip()
    return repr(text if len(text) <= _QUOTE_CHARS else text[:_QUOTE_CHARS] + "...")


def _step(words: str) -> PlanStep:
    name, *args = words.lower().split()
    return PlanStep(name, tuple(args))


def _is_ascii(text: str) -> bool:
    return all(ord(ch) < 128 for ch in text)


def _steps_of_line(line: str, number: int) -> list[PlanStep]:
    """Return the steps written on one line of plan text (usually one, none for a comment)."""
    code = line.split(";", 1)[0]
    steps: list[PlanStep] = []
    position = 0
    while True:
        gap = _LINE_GAP.match(code, position)
        position = gap.end() if gap else position
        if position >= len(code):
            return steps
        match = _STEP.match(code, position)
        if match is None or not _is_ascii(match.group(0)):
            raise PlanSyntaxError(
                f"line {number}: {_quote(line)} is not a ground action like '(pick-up b1)'; "
                "write one action a line, in parentheses, with ';' for comments"
            )
        steps.append(_step(match.group(1)))
        position = match.end()


def _parse_text(text: str) -> tuple[PlanStep, ...]:
    steps: list[PlanStep] = []
    for number, line in enumerate(text.splitlines(), start=1):
        steps.extend(_steps_of_line(line, number))
    return tuple(steps)


def _parse_item(item: str, number: int) -> PlanStep:
    text = item.strip()
    match = _STEP.fullmatch(text) or _BARE_STEP.fullmatch(text)
    if match is None or not _is_ascii(text):
        raise PlanSyntaxError(
            f"step {number}: {_quote(item)} is not a ground action like '(pick-up b1)' "
            "or 'pick-up b1'; give exactly one action per list item"
        )
    return _step(match.group(1) if match.re is _STEP else match.group(0))


def parse_plan(text_or_steps: str | Sequence[str]) -> tuple[PlanStep, ...]:
    """Read a plan from ``sas_plan`` text or from a list of step strings.

    Text: one ``(name arg ...)`` a line; ``;`` starts a comment; blank lines are skipped. A list:
    one step an item, with or without parentheses. Raises ``PlanSyntaxError`` naming the line
    (or, for a list, the 1-based step) that is not a ground action.
    """
    if isinstance(text_or_steps, str):
        return _parse_text(text_or_steps)
    steps: list[PlanStep] = []
    for number, item in enumerate(text_or_steps, start=1):
        if not isinstance(item, str):
            raise PlanSyntaxError(
                f"step {number}: expected a step string, got {type(item).__name__}"
            )
        steps.append(_parse_item(item, number))
    return tuple(steps)
