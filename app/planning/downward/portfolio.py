"""Run a portfolio: its configs one after another inside one budget, the first plan wins.

Each component gets the budget left times its share of the shares left, so time a component does
not use (it failed fast, or proved nothing) goes to the ones after it. A proof settles the
question for all of them: ``unsolvable`` from a complete search, invalid input, or cancellation
ends the run; a timeout, memout or error moves on to the next component.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import replace

from app.planning.downward.configs import CONFIGS, PORTFOLIOS, Portfolio, get_portfolio
from app.planning.downward.solve import Outcome, SolveResult, SolverLimits, solve

__all__ = ["is_portfolio", "planner_choices", "solve_portfolio", "solve_with"]

_FINAL = frozenset({Outcome.SOLVED, Outcome.UNSOLVABLE, Outcome.INVALID_INPUT, Outcome.CANCELLED})
_DEFAULT_LIMITS = SolverLimits()  # frozen, so one shared default is safe
_MIN_SHARE_S = 1.0
"""A component with less time than this cannot even translate a small task; it is skipped."""


def is_portfolio(name: str) -> bool:
    return name in PORTFOLIOS


def planner_choices() -> tuple[str, ...]:
    """The names ``solve_with`` accepts: every single config, then every portfolio."""
    return (*CONFIGS, *PORTFOLIOS)


def solve_portfolio(
    domain_text: str,
    problem_text: str,
    *,
    portfolio: str | Portfolio,
    limits: SolverLimits = _DEFAULT_LIMITS,
    cancel: threading.Event | None = None,
    on_running: Callable[[], None] | None = None,
) -> SolveResult:
    """Run the portfolio's components in order within ``limits.time_limit_s`` in all.
    ``on_running``: as ``solve``'s, called for each component that runs.

    The result is the winning (or last) component's, with ``config`` written
    ``portfolio/component``, the planner times summed over the components that ran, and a
    message that names what the earlier ones did.
    """
    chosen = portfolio if isinstance(portfolio, Portfolio) else get_portfolio(portfolio)
    deadline = time.monotonic() + limits.time_limit_s
    ran: list[SolveResult] = []
    for index, component in enumerate(chosen.components):
        left = deadline - time.monotonic()
        shares = sum(c.share for c in chosen.components[index:])
        budget = left * component.share / shares
        last = index == len(chosen.components) - 1
        if budget < _MIN_SHARE_S and not (last and not ran):
            continue
        result = solve(domain_text, problem_text, config=component.config,
                       limits=replace(limits, time_limit_s=max(budget, 0.001)), cancel=cancel,
                       on_running=on_running)
        ran.append(result)
        if result.outcome in _FINAL:
            break
    return _combined(chosen, ran)


def _combined(portfolio: Portfolio, ran: list[SolveResult]) -> SolveResult:
    final = ran[-1]
    earlier = "; ".join(f"{r.config}: {r.outcome} after {r.planner_time_s:.1f} s" for r in ran[:-1])
    message = final.message + (f" (before: {earlier})" if earlier else "")
    return replace(
        final,
        config=f"{portfolio.name}/{final.config}",
        planner_time_s=sum(r.planner_time_s for r in ran),
        translate_time_s=sum(r.translate_time_s for r in ran),
        search_time_s=sum(r.search_time_s for r in ran),
        message=message,
    )


def solve_with(
    domain_text: str,
    problem_text: str,
    *,
    config: str,
    limits: SolverLimits = _DEFAULT_LIMITS,
    cancel: threading.Event | None = None,
    on_running: Callable[[], None] | None = None,
) -> SolveResult:
    """``solve`` for a config name, ``solve_portfolio`` for a portfolio name."""
    if is_portfolio(config):
        return solve_portfolio(domain_text, problem_text, portfolio=config, limits=limits,
                               cancel=cancel, on_running=on_running)
    return solve(domain_text, problem_text, config=config, limits=limits, cancel=cancel,
                 on_running=on_running)
