"""Errors of the planning core.

Each carries a message a person (and the repair LLM) can act on; the service maps them to
problem-details responses in one place (``app/api/errors.py``).
"""

from __future__ import annotations


class PlanningError(Exception):
    """Base of every error raised by ``app.planning``."""

    code = "planning_error"


class PDDLParseError(PlanningError):
    """A domain or problem text is not PDDL the translator accepts."""

    code = "pddl_parse_error"


class UnsupportedRequirementError(PDDLParseError):
    """A domain or problem declares a requirement that the planner or the validator does not
    support (``requirements``: those labels, as written)."""

    code = "unsupported_requirement"

    def __init__(self, message: str, requirements: tuple[str, ...]) -> None:
        super().__init__(message)
        self.requirements = requirements


class DomainMismatchError(PlanningError):
    """A problem names another domain than the one it is solved against."""

    code = "domain_mismatch"


class ExtractionFormatError(PlanningError):
    """An extraction is not even shaped like the extraction JSON (not an object, no lists)."""

    code = "extraction_format_error"


class GoalNotConjunctiveError(ExtractionFormatError):
    """A problem's goal is not a conjunction of literals (``connectives``: what else it uses,
    e.g. ``or``): an extraction states goal facts, so it cannot say that goal."""

    code = "goal_not_conjunctive"

    def __init__(self, message: str, connectives: tuple[str, ...]) -> None:
        super().__init__(message)
        self.connectives = connectives


class PlannerUnavailableError(PlanningError):
    """The Fast Downward binaries cannot be found or started."""

    code = "planner_unavailable"


class PlanSyntaxError(PlanningError):
    """A plan text cannot be read as a sequence of ground actions."""

    code = "plan_syntax_error"
