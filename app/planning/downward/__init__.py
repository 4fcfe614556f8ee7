"""Fast Downward as the service runs it: ``solve`` one config, ``solve_with`` a config or a
portfolio by name, under ``SolverLimits``, to a ``SolveResult`` with a closed ``Outcome``.

The rest of the service imports this face; ``warm`` (the warm translator), ``installation``
and ``process_guard`` are the process-wide parts the composition root starts and sweeps.
"""

from app.planning.downward.configs import (
    CONFIGS,
    DEFAULT_CONFIG,
    DEFAULT_PORTFOLIO,
    PORTFOLIOS,
    PlannerConfig,
    Portfolio,
    UnknownPlannerConfigError,
)
from app.planning.downward.exitcodes import Outcome
from app.planning.downward.installation import PlannerPaths, planner_paths, planner_version
from app.planning.downward.portfolio import planner_choices, solve_with
from app.planning.downward.process import SolverLimits
from app.planning.downward.progress import f_bound
from app.planning.downward.solve import SolveResult, solve

__all__ = [
    "CONFIGS", "DEFAULT_CONFIG", "DEFAULT_PORTFOLIO", "PORTFOLIOS", "Outcome", "PlannerConfig",
    "PlannerPaths", "Portfolio", "SolveResult", "SolverLimits", "UnknownPlannerConfigError",
    "f_bound", "planner_choices", "planner_paths", "planner_version", "solve", "solve_with",
]
