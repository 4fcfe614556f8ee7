"""The named Fast Downward search configurations a domain or a request can choose.

Each name maps to the ``--search`` string the search binary gets. The strings of ``lama-first``,
``seq-opt-lmcut`` and ``seq-opt-bjolp`` are the ones the driver's aliases of Fast Downward 26.x
expand to, so a plan we find is the plan the driver would find; ``lazy-greedy-ff`` is the
plain greedy search with the FF heuristic, a cheap second opinion when the landmark
heuristic is slow to set up. ``wastar-ff-add`` is a component of Fast Downward's Stone Soup
portfolios, the one ``PORTFOLIOS`` runs after lama-first.

A portfolio (``PORTFOLIOS``) is an ordered list of configs with time shares, run one after
another inside one budget by ``app.planning.downward.portfolio``; the first plan wins.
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
        # Component fdss-2018-29 of the Fast Downward Stone Soup 2018 portfolio (Seipp and
        # Röger, IPC 2018), kept in seq-sat-fdss-2023 with a 90 s share: lazy weighted A*
        # over 4g + 5h with FF and additive heuristics and preferred operators. A low weight
        # keeps it out of the dead ends greedy search walks into (floortile: a painted tile can
        # never be entered again). Written as the 2023 portfolio writes it, without its bound.
        name="wastar-ff-add",
        search=(
            "let(hadd,eval_modify_costs(add(),cost_type=plusone),let(hff,ff(),"
            "lazy(alt([tiebreaking([sum([weight(g(),4),weight(hff,5)]),hff]),"
            "tiebreaking([sum([weight(g(),4),weight(hff,5)]),hff],pref_only=true),"
            "tiebreaking([sum([weight(g(),4),weight(hadd,5)]),hadd]),"
            "tiebreaking([sum([weight(g(),4),weight(hadd,5)]),hadd],pref_only=true)],"
            "boost=2537),preferred=[hff,hadd],reopen_closed=true)))"
        ),
        optimal=False,
        summary="lazy weighted A* (4g + 5h) over FF and add with preferred operators "
        "(Stone Soup 2018 component; slower, avoids dead ends)",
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


@dataclass(frozen=True)
class PortfolioComponent:
    config: str
    """A name in ``CONFIGS``."""
    share: float
    """Relative share of the budget; what a component leaves unused goes to the next ones."""


@dataclass(frozen=True)
class Portfolio:
    name: str
    components: tuple[PortfolioComponent, ...]
    summary: str


DEFAULT_PORTFOLIO = "portfolio"

_PORTFOLIO_LIST = (
    Portfolio(
        name=DEFAULT_PORTFOLIO,
        components=(
            # lama-first first, with more time than the fast path gives it (a fifth of the slow
            # budget, 100 s of 500): whatever it solves there the portfolio solves the same way.
            PortfolioComponent("lama-first", 1.0),
            PortfolioComponent("wastar-ff-add", 4.0),
        ),
        summary="lama-first, then weighted A* (4g + 5h) with the rest of the budget",
    ),
)

PORTFOLIOS: Mapping[str, Portfolio] = MappingProxyType({p.name: p for p in _PORTFOLIO_LIST})


def get_portfolio(name: str) -> Portfolio:
    """Return the portfolio called ``name``; raise ``UnknownPlannerConfigError`` if none is."""
    try:
        return PORTFOLIOS[name]
    except KeyError:
        raise UnknownPlannerConfigError(name) from None
