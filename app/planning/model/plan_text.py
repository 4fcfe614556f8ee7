"""Read plans: Fast Downward ``sas_plan`` text or a list of step strings, into ground steps.

A plan is a sequence of ground actions ``(name arg ...)``. The planner writes one a line, with
``;`` comments (its last line is ``; cost = 4 (unit cost)``); clients send lists of steps with or
without the parentheses. Temporal planners (and VAL) write timestamped lines,
``0.000: (pick-up b1) [1.000]``; those are read too, in the order of their start times. Names are
lower-cased, as the translator lower-cases the PDDL it reads, so ``(PICK-UP B1)`` and
``pick-up b1`` name the same step.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

from app.planning.model.errors import PlanSyntaxError

# A name is what the translator's tokenizer would read as one token: no whitespace, no
# parentheses, no comment start. The translator also refuses non-ASCII text.
_NAME = r"[^\s();]+"
_STEP = re.compile(rf"\(\s*({_NAME}(?:\s+{_NAME})*)\s*\)")
_BARE_STEP = re.compile(rf"{_NAME}(?:\s+{_NAME})*")
_LINE_GAP = re.compile(r"\s*")
_NUMBER = r"\d+(?:\.\d*)?|\.\d+"
_TIMESTAMPED = re.compile(
    rf"\s*({_NUMBER})\s*:\s*(\(\s*{_NAME}(?:\s+{_NAME})*\s*\))\s*(?:\[\s*(?:{_NUMBER})\s*\])?\s*"
)
_TIME_PREFIX = re.compile(rf"\s*(?:{_NUMBER})\s*:")

# Quoted back in error messages; a longer line is cut so a pasted essay stays readable.
_QUOTE_CHARS = 60


class PlanForm(StrEnum):
    """How a plan was written."""

    PLAIN = "plain"
    """One ``(action)`` a line, as Fast Downward's ``sas_plan``."""
    TIMESTAMPED = "timestamped"
    """``start: (action) [duration]`` lines, as temporal planners print them."""
    LIST = "list"
    """A list of step strings."""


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


def _timestamped(line: str, number: int) -> tuple[float, PlanStep]:
    match = _TIMESTAMPED.fullmatch(line.split(";", 1)[0])
    if match is None or not _is_ascii(match.group(0)):
        raise PlanSyntaxError(
            f"line {number}: {_quote(line)} is not a timestamped action like "
            "'0.000: (pick-up b1) [1.000]'"
        )
    return float(match.group(1)), _step(match.group(2)[1:-1])


def _parse_text(text: str) -> tuple[tuple[PlanStep, ...], PlanForm]:
    lines = [(n, line) for n, line in enumerate(text.splitlines(), start=1)
             if line.split(";", 1)[0].strip()]
    timed = [_TIME_PREFIX.match(line) is not None for _, line in lines]
    if not any(timed):
        steps: list[PlanStep] = []
        for number, line in lines:
            steps.extend(_steps_of_line(line, number))
        return tuple(steps), PlanForm.PLAIN
    if not all(timed):
        number, line = lines[timed.index(False)]
        raise PlanSyntaxError(
            f"line {number}: {_quote(line)} has no start time, but other lines do; "
            "write every line as '0.000: (pick-up b1)' or none"
        )
    started = [_timestamped(line, number) for number, line in lines]
    # Sorted by start time, stably: the order they are applied in, as VAL does.
    return tuple(step for _, step in sorted(started, key=lambda pair: pair[0])), PlanForm.TIMESTAMPED


def _parse_item(item: str, number: int) -> PlanStep:
    text = item.strip()
    timed = _TIMESTAMPED.fullmatch(text)
    if timed is not None and _is_ascii(text):
        return _step(timed.group(2)[1:-1])
    match = _STEP.fullmatch(text) or _BARE_STEP.fullmatch(text)
    if match is None or not _is_ascii(text):
        raise PlanSyntaxError(
            f"step {number}: {_quote(item)} is not a ground action like '(pick-up b1)' "
            "or 'pick-up b1'; give exactly one action per list item"
        )
    return _step(match.group(1) if match.re is _STEP else match.group(0))


@dataclass(frozen=True)
class ReadPlan:
    steps: tuple[PlanStep, ...]
    form: PlanForm


def parse_plan(text_or_steps: str | Sequence[str]) -> tuple[PlanStep, ...]:
    """Read a plan from ``sas_plan`` text or from a list of step strings.

    Text: one ``(name arg ...)`` a line, or ``0.000: (name arg ...) [1.000]`` lines (all or
    none); ``;`` starts a comment; blank lines are skipped. A list: one step an item, with or
    without parentheses. Raises ``PlanSyntaxError`` naming the line (or, for a list, the 1-based
    step) that is not a ground action.
    """
    return read_plan(text_or_steps).steps


def read_plan(text_or_steps: str | Sequence[str]) -> ReadPlan:
    """Read a plan as ``parse_plan`` does, and say which form it was written in."""
    if isinstance(text_or_steps, str):
        return ReadPlan(*_parse_text(text_or_steps))
    steps: list[PlanStep] = []
    for number, item in enumerate(text_or_steps, start=1):
        if not isinstance(item, str):
            raise PlanSyntaxError(
                f"step {number}: expected a step string, got {type(item).__name__}"
            )
        steps.append(_parse_item(item, number))
    return ReadPlan(tuple(steps), PlanForm.LIST)
