"""Level-3 diagnosis: why a planning task has (or may have) no plan, and what to add so it has.

The public face of the subpackage; its modules import each other's public names only.
"""

from app.planning.diagnose.reachability import goal_relaxed_reachable
from app.planning.diagnose.root_cause import RootCause, find_root_cause
from app.planning.diagnose.solve_report import outcome_diagnostics
from app.planning.diagnose.unsolvable import (
    MAX_DIAGNOSTICS,
    diagnose_unsolved,
    invariant_groups,
    relaxed_reachable_atoms,
)

__all__ = [
    "MAX_DIAGNOSTICS",
    "RootCause",
    "diagnose_unsolved",
    "find_root_cause",
    "goal_relaxed_reachable",
    "invariant_groups",
    "outcome_diagnostics",
    "relaxed_reachable_atoms",
]
