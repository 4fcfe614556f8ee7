"""The export formats by name, in one place for the API and the CLI.

``PlanFormat.JSON`` (the structured plan, ``to_json``), ``PDDL`` (an IPC plan file) and ``BT``
(BehaviorTree.CPP v4 XML). Which one a request's ``Accept`` asks for is HTTP's business:
``app.api.negotiation``.
"""

from __future__ import annotations

from collections.abc import Callable
from enum import StrEnum
from typing import Any

from app.planning.export.behavior_tree import to_behavior_tree
from app.planning.export.json_plan import to_json
from app.planning.export.pddl_plan import to_pddl_plan
from app.planning.export.structured import StructuredPlan
from app.planning.model.errors import PlanningError


class PlanFormat(StrEnum):
    JSON = "json"
    PDDL = "pddl"
    BT = "bt"


DEFAULT_FORMAT = PlanFormat.JSON


class UnknownPlanFormatError(PlanningError):
    """A format name that is not one of ``PlanFormat``."""

    code = "unknown_plan_format"


_WRITERS: dict[PlanFormat, Callable[[StructuredPlan, bool], dict[str, Any] | str]] = {
    PlanFormat.JSON: lambda plan, _checks: to_json(plan),
    PlanFormat.PDDL: lambda plan, _checks: to_pddl_plan(plan),
    PlanFormat.BT: lambda plan, checks: to_behavior_tree(plan, checks=checks),
}


def parse_format(name: str) -> PlanFormat:
    """Return the format of that name (any case); ``UnknownPlanFormatError`` names the known ones."""
    try:
        return PlanFormat(name.strip().lower())
    except ValueError:
        known = ", ".join(f.value for f in PlanFormat)
        raise UnknownPlanFormatError(f"unknown plan format {name!r}; known: {known}") from None


def export(plan: StructuredPlan, fmt: PlanFormat, *, checks: bool = False) -> dict[str, Any] | str:
    """Return the plan in the format: JSON data for ``json``, text for ``pddl`` and ``bt``.
    ``checks`` adds the precondition ``Condition`` nodes to ``bt`` (the others ignore it)."""
    return _WRITERS[fmt](plan, checks)
