"""Run Fast Downward on a domain and a problem text and say what came of it.

We run the two components ourselves instead of the ``fast-downward.py`` driver: the translator
writes ``output.sas``, the search binary reads it and writes ``sas_plan``. That saves the
driver's own interpreter start and imports on every call, and the warm translator (``warm``)
saves ours: a helper that imported the translator once forks each component. How a component
is limited, watched and stopped is ``process``; what its exit means is ``exitcodes``; the plan is
read by ``validate.plan_text``, the one plan reader.

``solve`` blocks; the service calls it in a worker thread and sets ``cancel`` to stop it.
"""

from __future__ import annotations

import math
import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from app.planning.downward.configs import CONFIGS, DEFAULT_CONFIG, PlannerConfig, get_config
from app.planning.downward.exitcodes import Outcome, Verdict, search_verdict, translate_verdict
from app.planning.downward.installation import PlannerPaths, planner_paths, planner_version
from app.planning.downward.process import (
    OUTPUT_TAIL_BYTES,
    Run,
    SolverLimits,
)
from app.planning.downward.process_guard import work_dir
from app.planning.downward.warm import run_planner_component
from app.planning.model.errors import PlanSyntaxError
from app.planning.model.plan_text import parse_plan

__all__ = [
    "OUTPUT_TAIL_BYTES",
    "Outcome",
    "PlannerPaths",
    "SolveResult",
    "SolverLimits",
    "available_configs",
    "planner_paths",
    "planner_version",
    "solve",
]

_COST_LINE = re.compile(r"^;\s*cost\s*=\s*(\d+)", re.MULTILINE)


@dataclass(frozen=True)
class SolveResult:
    outcome: Outcome
    plan: tuple[str, ...]
    """Steps like ``(pick-up b1)``, lower case, in order; empty unless solved."""
    cost: int | None
    config: str
    planner_time_s: float
    """Wall time of translate and search."""
    translate_time_s: float
    search_time_s: float
    exit_code: int | None
    """Of the last component that ran; None when it was killed or never started."""
    message: str
    """One line a person can act on."""
    stdout: str
    stderr: str

_DEFAULT_LIMITS = SolverLimits()  # frozen, so one shared default is safe


def available_configs() -> tuple[str, ...]:
    """Return the names ``solve`` accepts as ``config``."""
    return tuple(CONFIGS)


def tail_text(*parts: str) -> str:
    """The parts joined, cut to their last OUTPUT_TAIL_BYTES."""
    text = "".join(parts)
    data = text.encode("utf-8", errors="replace")
    if len(data) <= OUTPUT_TAIL_BYTES:
        return text
    return data[-OUTPUT_TAIL_BYTES:].decode("utf-8", errors="ignore")


def _result(
    verdict: Verdict,
    config: PlannerConfig,
    runs: tuple[Run, ...],
    *,
    plan: tuple[str, ...] = (),
    cost: int | None = None,
) -> SolveResult:
    translate_s = runs[0].wall_s if runs else 0.0
    search_s = runs[1].wall_s if len(runs) > 1 else 0.0
    return SolveResult(
        outcome=verdict.outcome,
        plan=plan,
        cost=cost,
        config=config.name,
        planner_time_s=translate_s + search_s,
        translate_time_s=translate_s,
        search_time_s=search_s,
        exit_code=runs[-1].exit_code if runs else None,
        message=verdict.message,
        stdout=tail_text(*(run.stdout for run in runs)),
        stderr=tail_text(*(run.stderr for run in runs)),
    )


def _solved(
    verdict: Verdict, config: PlannerConfig, runs: tuple[Run, Run], work: Path
) -> SolveResult:
    plan_file = work / "sas_plan"
    if not plan_file.is_file():
        failed = Verdict(Outcome.ERROR, "the search reported a plan but wrote no plan file")
        return _result(failed, config, runs)
    text = plan_file.read_text(encoding="utf-8", errors="replace")
    try:
        plan = tuple(str(step) for step in parse_plan(text))
    except PlanSyntaxError as err:
        unreadable = Verdict(Outcome.ERROR, f"the search wrote a plan we cannot read: {err}")
        return _result(unreadable, config, runs)
    found = _COST_LINE.search(text)
    cost = int(found.group(1)) if found else None
    if plan:
        shown = f"{len(plan)} steps" + (f", cost {cost}" if cost is not None else "")
        message = f"{verdict.message}: {shown}"
    else:
        message = f"{verdict.message}: the goal already holds in the initial state (empty plan)"
    return _result(Verdict(Outcome.SOLVED, message), config, runs, plan=plan, cost=cost)


def solve(
    domain_text: str,
    problem_text: str,
    *,
    config: str | PlannerConfig = DEFAULT_CONFIG,
    limits: SolverLimits = _DEFAULT_LIMITS,
    cancel: threading.Event | None = None,
    on_running: Callable[[], None] | None = None,
) -> SolveResult:
    """Translate and search; return what happened, never raise for a bad or hard task.
    ``config``: a name in ``CONFIGS``, or a config built for one call (a cost-bounded search).
    ``on_running`` is called once the translator runs in its own process (the task's files
    are written by then): the caller's process has its CPU to itself again.

    Raises UnknownPlannerConfigError for an unknown ``config`` and PlannerUnavailableError
    when Fast Downward is not installed or cannot be started.
    """
    chosen = config if isinstance(config, PlannerConfig) else get_config(config)
    paths = planner_paths()
    if cancel is not None and cancel.is_set():
        return _result(Verdict(Outcome.CANCELLED, "cancelled before the planner started"),
                       chosen, ())
    deadline = time.monotonic() + limits.time_limit_s
    memory = limits.memory_limit_mb * 1024 * 1024
    with work_dir(min_free_bytes=memory) as work:  # the SAS text stays within the memory limit
        (work / "domain.pddl").write_text(domain_text, encoding="utf-8")
        (work / "problem.pddl").write_text(problem_text, encoding="utf-8")
        translate = run_planner_component(
            "translate", ("domain.pddl", "problem.pddl", "--sas-file", "output.sas"),
            paths=paths, work=work, stdin_name=None, memory=memory,
            cpu_s=math.ceil(limits.time_limit_s), deadline=deadline, cancel=cancel,
            on_running=on_running, niceness=limits.extra_niceness,
        )
        stopped = translate_verdict(translate, limits)
        if stopped is not None:
            return _result(stopped, chosen, (translate,))
        cpu_s = max(1, math.ceil(deadline - time.monotonic()))
        search = run_planner_component(
            "search", ("--search", chosen.search, "--internal-plan-file", "sas_plan"),
            paths=paths, work=work, stdin_name="output.sas", memory=memory, cpu_s=cpu_s,
            deadline=deadline, cancel=cancel, niceness=limits.extra_niceness,
        )
        verdict = search_verdict(search, chosen, limits)
        if verdict.outcome is Outcome.SOLVED:
            return _solved(verdict, chosen, (translate, search), work)
        return _result(verdict, chosen, (translate, search))
