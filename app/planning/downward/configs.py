"""The named Fast Downward search configurations a domain or a request can choose.

Each name maps to the ``--search`` string the search binary gets. The strings of ``lama-first``,
``seq-opt-lmcut`` and ``seq-opt-bjolp`` are the ones the driver's aliases of Fast Downward 26.x
expand to, so a plan we find is the plan the driver would find; ``lazy-greedy-ff`` is the
plain greedy search with the FF heuristic, a cheap second opinion when the landmark
heuristic is slow to set up.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from app.planning.model.errors import PlanningError

DEFAULT_CONFIG = "lama-first"


class UnknownPlannerConfigError(PlanningError, ValueError):
    """A configuration name that is not one of ``available_configs()``."""

    code = "unknown_planner_config"

    def __init__(self, name: str) -> None:
        self.name = name
        known = ", ".join(CONFIGS)
        super().__init__(f"unknown planner config '{name}'; known configs: {known}")


@dataclass(frozen=True)
class PlannerConfig:
    name: str
    search: str
    """The argument of ``downward --search``."""
    optimal: bool
    """Whether a plan it finds has minimal cost."""
    summary: str


_CONFIG_LIST = (
    PlannerConfig(
        name="lama-first",
        search=(
            "let(hlm,eval_modify_costs(landmark_sum(lm_factory=lm_reasonable_orders_hps("
            "lm_rhw()),pref=false),cost_type=one),"
            "let(hff,eval_modify_costs(ff(),cost_type=one),"
            "lazy_greedy([hff,hlm],preferred=[hff,hlm],cost_type=one,reopen_closed=false)))"
        ),
        optimal=False,
        summary="first plan of LAMA: greedy search with FF and landmarks (fast, not optimal)",
    ),
    PlannerConfig(
        name="seq-opt-lmcut",
        search="astar(lmcut())",
        optimal=True,
        summary="A* with LM-cut (optimal; refuses conditional effects)",
    ),
    PlannerConfig(
        name="seq-opt-bjolp",
        search=(
            "let(lmc,landmark_cost_partitioning(lm_reasonable_orders_hps("
            "lm_merged([lm_rhw(),lm_hm(m=1)]))),astar(lmc,lazy_evaluator=lmc))"
        ),
        optimal=True,
        summary="A* with landmark cost partitioning (optimal; refuses conditional effects)",
    ),
    PlannerConfig(
        name="seq-opt-ipdb",
        search="astar(ipdb(pdb_max_size=200000,collection_max_size=2000000))",
        optimal=True,
        # Smaller pattern databases than the defaults: built in a fraction of the time on the
        # household domains, same optimal plans (DELTA gt_cost on all 8 tasks).
        summary="A* with the iPDB pattern-database heuristic (optimal)",
    ),
    PlannerConfig(
        name="lazy-greedy-ff",
        search="let(hff,ff(),lazy_greedy([hff],preferred=[hff]))",
        optimal=False,
        summary="lazy greedy search with the FF heuristic and preferred operators",
    ),
)

CONFIGS: Mapping[str, PlannerConfig] = MappingProxyType({c.name: c for c in _CONFIG_LIST})


def get_config(name: str) -> PlannerConfig:
    """Return the configuration called ``name``; raise ``UnknownPlannerConfigError`` if none is."""
    try:
        return CONFIGS[name]
    except KeyError:
        raise UnknownPlannerConfigError(name) from None
