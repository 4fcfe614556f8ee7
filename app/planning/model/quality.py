"""What a job asks of its plan after the first one: a closed set the domain file, the settings
and the request share (the searches are ``app.planning.improve``'s)."""

from __future__ import annotations

from enum import StrEnum

__all__ = ["PlanQuality"]


class PlanQuality(StrEnum):
    """What a job asks of its plan after the first one (``POST /v1/plans``' ``quality``)."""

    FIRST = "first"
    """The first valid plan, nothing more."""
    IMPROVE = "improve"
    """The first plan at once, then cheaper ones (anytime search, then an optimal one with the
    time left) within the job's improvement budget."""
    OPTIMAL = "optimal"
    """As ``IMPROVE``, with most of the budget for the optimal search (a proof)."""
