"""The one choice of an export format by name and by ``Accept`` (app/planning/export/formats.py)."""

from __future__ import annotations

import pytest
from plan_export_support import LAMPS_DOMAIN, LAMPS_PLAN, LAMPS_PROBLEM

from app.planning.export import (
    DEFAULT_FORMAT,
    NotAcceptableError,
    PlanFormat,
    UnknownPlanFormatError,
    content_type,
    export,
    media_types,
    negotiate,
    parse_format,
    structured_plan,
    to_behavior_tree,
    to_json,
    to_pddl_plan,
)
from app.planning.model.pddl import parse_task


@pytest.mark.parametrize(("name", "accept", "fmt", "served"), [
    (None, None, PlanFormat.JSON, "application/json"),
    (None, "", PlanFormat.JSON, "application/json"),
    (None, "*/*", PlanFormat.JSON, "application/json"),
    (None, "application/*", PlanFormat.JSON, "application/json"),
    (None, "text/*", PlanFormat.PDDL, "text/plain; charset=utf-8"),
    (None, "Application/XML", PlanFormat.BT, "application/xml; charset=utf-8"),
    (None, "text/xml;q=0.9, application/json;q=0.8", PlanFormat.BT, "text/xml; charset=utf-8"),
    (None, "application/json;q=0.2, application/x-pddl-plan", PlanFormat.PDDL,
     "application/x-pddl-plan; charset=utf-8"),
    # Refused (q=0) ranges are passed over; ties keep the header's order.
    (None, "application/xml;q=0, text/plain", PlanFormat.PDDL, "text/plain; charset=utf-8"),
    (None, "text/plain, application/xml", PlanFormat.PDDL, "text/plain; charset=utf-8"),
    (None, "image/png, */*;q=0.1", PlanFormat.JSON, "application/json"),
    ("bt", "text/plain", PlanFormat.BT, "application/xml; charset=utf-8"),
    (" PDDL ", "application/json", PlanFormat.PDDL, "text/plain; charset=utf-8"),
])
def test_negotiate(name: str | None, accept: str | None, fmt: PlanFormat, served: str) -> None:
    assert negotiate(name, accept) == (fmt, served)


def test_refusals_name_what_is_known() -> None:
    with pytest.raises(UnknownPlanFormatError, match="known: json, pddl, bt"):
        negotiate("yaml", "application/json")
    with pytest.raises(NotAcceptableError, match="application/x-pddl-plan"):
        negotiate(None, "image/png, text/html;q=0.5")
    with pytest.raises(NotAcceptableError):
        negotiate(None, "application/json;q=0")
    assert parse_format("Bt") is PlanFormat.BT and DEFAULT_FORMAT is PlanFormat.JSON


def test_media_types_and_content_types() -> None:
    assert media_types(PlanFormat.PDDL)[0] == "text/plain"
    assert content_type(PlanFormat.BT) == "application/xml; charset=utf-8"
    assert content_type(PlanFormat.BT, "text/xml") == "text/xml; charset=utf-8"
    # A type of another format is not this one's.
    assert content_type(PlanFormat.JSON, "text/plain") == "application/json"


def test_export_is_the_exporters() -> None:
    plan = structured_plan(parse_task(LAMPS_DOMAIN, LAMPS_PROBLEM), LAMPS_PLAN)
    assert export(plan, PlanFormat.JSON) == to_json(plan)
    assert export(plan, PlanFormat.PDDL, checks=True) == to_pddl_plan(plan)
    assert export(plan, PlanFormat.BT) == to_behavior_tree(plan)
    assert export(plan, PlanFormat.BT, checks=True) == to_behavior_tree(plan, checks=True)
    assert export(plan, PlanFormat.BT, checks=True) != export(plan, PlanFormat.BT)
