"""The export formats by name, and ``export`` as the exporters (app/planning/export/formats.py);
the choice by ``Accept`` is the API's (tests/api/test_negotiation.py)."""

from __future__ import annotations

import pytest
from plan_export_support import LAMPS_DOMAIN, LAMPS_PLAN, LAMPS_PROBLEM

from app.planning.export import (
    DEFAULT_FORMAT,
    PlanFormat,
    UnknownPlanFormatError,
    export,
    parse_format,
    structured_plan,
    to_behavior_tree,
    to_json,
    to_pddl_plan,
)
from app.planning.model.pddl import parse_task


def test_format_names() -> None:
    with pytest.raises(UnknownPlanFormatError, match="known: json, pddl, bt"):
        parse_format("yaml")
    assert parse_format("Bt") is PlanFormat.BT and parse_format(" PDDL ") is PlanFormat.PDDL
    assert DEFAULT_FORMAT is PlanFormat.JSON


def test_export_is_the_exporters() -> None:
    plan = structured_plan(parse_task(LAMPS_DOMAIN, LAMPS_PROBLEM), LAMPS_PLAN)
    assert export(plan, PlanFormat.JSON) == to_json(plan)
    assert export(plan, PlanFormat.PDDL, checks=True) == to_pddl_plan(plan)
    assert export(plan, PlanFormat.BT) == to_behavior_tree(plan)
    assert export(plan, PlanFormat.BT, checks=True) == to_behavior_tree(plan, checks=True)
    assert export(plan, PlanFormat.BT, checks=True) != export(plan, PlanFormat.BT)
