"""The validator reads timestamped plan lines (``0.000: (a b) [1.000]``) as VAL does, and says
which form it read."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.planning.model.errors import PlanSyntaxError
from app.planning.validate.validator import (
    PlanForm,
    PlanStep,
    parse_plan,
    read_plan,
    validate_texts,
)

ROOT = Path(__file__).resolve().parents[2]
DOMAIN = (ROOT / "domains" / "blocksworld" / "domain.pddl").read_text()
PROBLEM = """(define (problem two) (:domain blocksworld) (:objects a b)
  (:init (arm-empty) (on-table a) (on-table b) (clear a) (clear b)) (:goal (on a b)))"""


def test_timestamped_lines_are_read_in_start_time_order() -> None:
    text = "; found by a temporal planner\n1.001: (STACK a b) [1.000]\n0.000: (pickup a) [1]\n"
    read = read_plan(text)
    assert read.form is PlanForm.TIMESTAMPED
    assert read.steps == (PlanStep("pickup", ("a",)), PlanStep("stack", ("a", "b")))
    assert parse_plan("0: (pickup a)\n.5: (stack a b) ; no duration") == read.steps


def test_the_form_is_said_plain_list_or_timestamped() -> None:
    assert read_plan("(pickup a)\n(stack a b)\n; cost = 2").form is PlanForm.PLAIN
    assert read_plan(["pickup a", "0.000: (stack a b) [1.000]"]).form is PlanForm.LIST


def test_the_validator_accepts_timestamped_plans_and_says_so() -> None:
    timed = validate_texts(DOMAIN, PROBLEM, "0.000: (pickup a) [1.000]\n1.000: (stack a b) [1.000]")
    assert timed.valid and timed.steps == 2 and timed.plan_form is PlanForm.TIMESTAMPED
    assert timed.to_json()["plan_form"] == "timestamped"
    plain = validate_texts(DOMAIN, PROBLEM, "(pickup a)\n(stack a b)")
    assert plain.valid and plain.plan_form is PlanForm.PLAIN and "plan_form" not in plain.to_json()
    # The form is how the plan was written, not part of the verdict.
    assert timed == plain


@pytest.mark.parametrize("text, line", [
    ("0.000: (pickup a)\n(stack a b)", 2),
    ("0.000: (pickup a) (stack a b)", 1),
    ("0.000: (pickup a) [soon]", 1),
    ("x: (pickup a)", 1),
])
def test_malformed_timestamped_plans_name_the_line(text: str, line: int) -> None:
    with pytest.raises(PlanSyntaxError, match=rf"^line {line}:"):
        parse_plan(text)
