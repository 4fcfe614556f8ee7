"""Plans by quality: the first plan a configuration finds, or an optimal one within the budget.

``Quality.FIRST`` runs the chosen configuration and answers its first plan, as the service always
did. ``Quality.OPTIMAL`` runs a satisficing configuration first, for a plan to fall back on, then
an optimal one (A* with an admissible heuristic) with the time left. A plan that optimal search
finishes with is optimal; otherwise the fallback is answered, with the lower bound the optimal
search reached (``downward.progress.f_bound``). Both plans are validated before either is
answered: the answer compares their costs and may claim a proof.
"""

from __future__ import annotations

import enum
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from app.planning.downward.configs import CONFIGS, DEFAULT_CONFIG
from app.planning.downward.portfolio import solve_with
from app.planning.downward.progress import f_bound
from app.planning.downward.solve import Outcome, SolveResult, SolverLimits
from app.planning.model.pddl import parse_task
from app.planning.validate import ValidationResult, validate_plan

__all__ = [
    "DEFAULT_OPTIMAL_CONFIG", "Quality", "QualityPlan", "QualityResult", "is_optimal_config",
    "plan_configs", "solve_for_quality",
]

DEFAULT_OPTIMAL_CONFIG = "seq-opt-lmcut"
_DEFAULT_LIMITS = SolverLimits()  # frozen, so one shared default is safe
_SETTLED = frozenset({Outcome.UNSOLVABLE, Outcome.INVALID_INPUT, Outcome.CANCELLED})
"""A first run's outcome that no other search can change."""
_MIN_OPTIMAL_S = 0.25
"""Less time than this is not worth an optimal search: the translator alone takes 0.02 to 0.08 s
of it on 7 to 14 blocks (its own log; perf/RESULTS.md, plan quality)."""


class Quality(enum.StrEnum):
    FIRST = "first"
    """The configuration's first plan (lama-first unless the domain or the request says)."""
    OPTIMAL = "optimal"
    """An optimal plan when one is proven within the time limit, else the first plan."""


@dataclass(frozen=True)
class QualityPlan:
    """Which searches a quality runs, in order."""

    first: str
    """A config or portfolio name: the plan answered for ``FIRST``, the fallback for ``OPTIMAL``."""
    optimal: str | None
    """The optimal config run after it with the time left; None for ``FIRST``."""


@dataclass(frozen=True)
class QualityResult:
    quality: Quality
    result: SolveResult
    """The answered run's outcome, plan and config; its planner times are summed over every
    run, and its message names what each did."""
    optimal: bool
    """True only when the plan's cost is proven minimal: an optimal search finished with the
    plan, or the lower bound it reached equals the fallback plan's cost."""
    lower_bound: int | None
    """No plan costs less: the optimal cost when proven, else the f-bound the optimal search
    reached; None when no optimal search ran far enough to say."""
    runs: tuple[SolveResult, ...]
    """Every search that ran, in order."""


def is_optimal_config(name: str) -> bool:
    """Whether ``name`` is a single config whose plans have minimal cost (a portfolio is not)."""
    config = CONFIGS.get(name)
    return config is not None and config.optimal


def plan_configs(quality: Quality, config: str) -> QualityPlan:
    """The searches for ``quality`` given the chosen ``config`` (the request's, else the
    domain's): for ``OPTIMAL`` an optimal ``config`` is the optimal search (after lama-first),
    any other is the fallback (before seq-opt-lmcut)."""
    if quality is Quality.FIRST:
        return QualityPlan(first=config, optimal=None)
    if is_optimal_config(config):
        return QualityPlan(first=DEFAULT_CONFIG, optimal=config)
    return QualityPlan(first=config, optimal=DEFAULT_OPTIMAL_CONFIG)


def solve_for_quality(
    domain_text: str,
    problem_text: str,
    *,
    quality: Quality,
    config: str,
    limits: SolverLimits = _DEFAULT_LIMITS,
    cancel: threading.Event | None = None,
    on_running: Callable[[], None] | None = None,
) -> QualityResult:
    """Run the searches ``plan_configs`` names within ``limits.time_limit_s`` in all and answer
    the best validated plan; never raise for a bad or hard task. ``on_running``: as ``solve``'s,
    called for each search that runs.

    Raises what ``solve_with`` raises for an unknown config or a missing planner.
    """
    plan = plan_configs(quality, config)
    deadline = time.monotonic() + limits.time_limit_s
    first = solve_with(domain_text, problem_text, config=plan.first, limits=limits,
                       cancel=cancel, on_running=on_running)
    if plan.optimal is None:
        proven = first.outcome is Outcome.SOLVED and (is_optimal_config(first.config)
                                                     or first.cost == 0)
        return QualityResult(quality=quality, result=first, optimal=proven,
                             lower_bound=first.cost if proven else None, runs=(first,))
    left = deadline - time.monotonic()
    if first.outcome in _SETTLED or first.cost == 0 or left < _MIN_OPTIMAL_S:
        return _answer(quality, domain_text, problem_text, first, None)
    # In turn, in one slot: side by side saves only the first plan's 0.04-0.41 s (perf/RESULTS.md)
    second = solve_with(domain_text, problem_text, config=plan.optimal,
                        limits=replace(limits, time_limit_s=left), cancel=cancel,
                        on_running=on_running)
    return _answer(quality, domain_text, problem_text, first, second)


def _answer(quality: Quality, domain_text: str, problem_text: str, first: SolveResult,
            second: SolveResult | None) -> QualityResult:
    runs = (first,) if second is None else (first, second)
    checked = _validated(domain_text, problem_text, runs)
    # A search whose plan failed validation is not trusted for a bound either.
    trusted = second is not None and checked[-1] is None
    bound = f_bound(second.stdout) if second is not None and trusted else None
    if second is not None and second.outcome is Outcome.SOLVED and checked[1] is None:
        note = (f"optimal; {first.config} found cost {first.cost} first"
                if first.outcome is Outcome.SOLVED else f"{first.config}: {first.outcome}")
        return QualityResult(quality=quality, result=_combined(second, runs, note), optimal=True,
                             lower_bound=second.cost, runs=runs)
    if first.outcome is Outcome.SOLVED and checked[0] is None:
        if first.cost == 0:  # no plan costs less than nothing (action costs are not negative)
            bound = 0
        proven = bound is not None and bound == first.cost
        note = _fallback_note(second, None if trusted else checked[-1], bound, proven)
        return QualityResult(quality=quality, result=_combined(first, runs, note),
                             optimal=proven, lower_bound=bound, runs=runs)
    invalid = next((c for c in checked if c is not None), None)
    last = runs[-1]
    if invalid is not None:
        last = replace(last, outcome=Outcome.ERROR, plan=(), cost=None,
                       message=f"the planner's plan failed validation: {invalid.reason}")
    return QualityResult(quality=quality, result=_combined(last, runs, None), optimal=False,
                         lower_bound=bound, runs=runs)


def _validated(domain_text: str, problem_text: str, runs: tuple[SolveResult, ...]
               ) -> tuple[ValidationResult | None, ...]:
    """For each run, its plan's failed validation, or None (valid, or no plan to check)."""
    if not any(run.outcome is Outcome.SOLVED for run in runs):
        return tuple(None for _ in runs)
    task = parse_task(domain_text, problem_text)
    verdicts = (validate_plan(task, run.plan) if run.outcome is Outcome.SOLVED else None
                for run in runs)
    return tuple(v if v is not None and not v.valid else None for v in verdicts)


def _fallback_note(second: SolveResult | None, invalid: ValidationResult | None,
                   bound: int | None, proven: bool) -> str:
    if second is None:
        return "optimal: it costs nothing" if proven else "no time was left for an optimal search"
    if invalid is not None:
        return f"not proven optimal: {second.config}'s plan failed validation: {invalid.reason}"
    if proven:
        return f"optimal: {second.config} proved no plan costs less than {bound}"
    reached = f"proved no plan costs less than {bound}" if bound is not None else "proved no bound"
    return (f"not proven optimal: {second.config} {reached} "
            f"({second.outcome} after {second.planner_time_s:.1f} s)")


def _combined(answered: SolveResult, runs: tuple[SolveResult, ...], note: str | None
              ) -> SolveResult:
    return replace(
        answered,
        planner_time_s=sum(r.planner_time_s for r in runs),
        translate_time_s=sum(r.translate_time_s for r in runs),
        search_time_s=sum(r.search_time_s for r in runs),
        message=answered.message + (f" ({note})" if note else ""),
    )
