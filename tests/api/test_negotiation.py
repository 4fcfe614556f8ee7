"""The choice of a plan's export format by name and by ``Accept`` (app/api/negotiation.py)."""

from __future__ import annotations

import pytest

from app.api.errors import NotAcceptable
from app.api.negotiation import content_type, media_types, negotiate
from app.planning.export import PlanFormat, parse_format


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
    assert negotiate(None if name is None else parse_format(name), accept) == (fmt, served)


def test_refusals_name_what_is_offered() -> None:
    with pytest.raises(NotAcceptable, match="application/x-pddl-plan"):
        negotiate(None, "image/png, text/html;q=0.5")
    with pytest.raises(NotAcceptable):
        negotiate(None, "application/json;q=0")


def test_media_types_and_content_types() -> None:
    assert media_types(PlanFormat.PDDL)[0] == "text/plain"
    assert content_type(PlanFormat.BT) == "application/xml; charset=utf-8"
    assert content_type(PlanFormat.BT, "text/xml") == "text/xml; charset=utf-8"
    # A type of another format is not this one's.
    assert content_type(PlanFormat.JSON, "text/plain") == "application/json"
