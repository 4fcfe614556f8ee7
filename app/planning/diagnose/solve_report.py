"""The Level-3 diagnostics of one planner outcome: the analysis on unsolvable, a warning on limits.

Every edge that runs the planner (the pipeline's attempts, ``duplex solve``, ``POST /v1/solve``)
answers a failed solve with this one list, so a client sending its own PDDL gets the same
explanation the slow system does.
"""

from __future__ import annotations

from app.planning.diagnose.common import LEVEL
from app.planning.diagnose.unsolvable import diagnose_unsolved
from app.planning.downward.solve import Outcome
from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.errors import PlanningError
from app.planning.model.pddl import parse_task

__all__ = ["outcome_diagnostics"]


def outcome_diagnostics(domain_text: str, problem_text: str,
                        outcome: Outcome) -> tuple[Diagnostic, ...]:
    """Explain a planner outcome: why no plan exists (unsolvable), or that a limit ran out.

    Solved and other outcomes (invalid input, errors, cancellation) carry their own message
    and get nothing here.
    """
    if outcome in (Outcome.TIMEOUT, Outcome.MEMOUT):
        # The analysis grounds the task as the planner does: after the planner ran out of time
        # or memory it would too, with no bound of its own. Say what happened instead; the
        # slow system first re-plans with its full budget.
        what = "time" if outcome is Outcome.TIMEOUT else "memory"
        return (Diagnostic(LEVEL, f"planner_{outcome}", f"the planner ran out of {what} before "
                           "it finished: the problem may be solvable with a larger budget",
                           Severity.WARNING),)
    if outcome is not Outcome.UNSOLVABLE:
        return ()
    try:
        return diagnose_unsolved(parse_task(domain_text, problem_text))
    except PlanningError as exc:
        return (Diagnostic(LEVEL, "diagnosis_failed", f"could not analyse the problem: {exc}",
                           Severity.WARNING),)
