"""The structured plan as an IPC plan file, the way Fast Downward writes ``sas_plan``."""

from __future__ import annotations

from app.planning.export.structured import StructuredPlan


def to_pddl_plan(plan: StructuredPlan) -> str:
    """Return one ``(action arg ...)`` a line, then ``; cost = N (unit cost)`` (or
    ``(general cost)`` when actions cost other than 1) as the last line."""
    kind = "unit cost" if plan.unit_cost else "general cost"
    lines = [step.pddl for step in plan.steps]
    lines.append(f"; cost = {plan.cost} ({kind})")
    return "\n".join(lines) + "\n"
