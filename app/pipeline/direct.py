"""The planner and the validator alone, on the PDDL a client sends (``POST /v1/solve`` and
``POST /v1/validate``): the texts parsed beside the planner, and what the outcome says of them."""

from __future__ import annotations

import asyncio
import threading
import time
from dataclasses import replace
from typing import Any

from app.pipeline.fast import first_of
from app.planning import (
    Diagnostic,
    DomainSpec,
    Outcome,
    PreparedProblem,
    SolveResult,
    SolverLimits,
    ValidationResult,
    outcome_diagnostics,
    prepare,
    validate_texts,
)
from app.planning.export import structured_plan, to_json
from app.planning.model.pddl import parse_task
from app.planning.problem import check_prepared, prepare_texts
from app.planning.quality import Quality, QualityResult, solve_for_quality


async def parse_beside_solve(
    spec: DomainSpec | None, domain_pddl: str | None, problem_pddl: str, *, config: str,
    quality: Quality, deadline: float, limits: SolverLimits, cancel: threading.Event,
) -> tuple[PreparedProblem, QualityResult]:
    """Plan for ``quality`` under ``limits`` (its memory; its time is what is left of the
    request's time limit, which ends at ``deadline``
    (``time.monotonic``), while the texts are parsed beside the planner (the parse was the whole
    gap between ``POST /v1/solve`` and ``solve()``, 58 ms on a large task: perf/RESULTS.md). A parse
    error is the answer, and stops the planner.

    The parse starts once the planner runs in its own process: beside the planner's start it
    held the GIL that the planner's thread needs to write the task and hand it over, at every
    switch (17 ms of a visitall 12x12 answer, perf/RESULTS.md round 4)."""
    prepared = await asyncio.to_thread(prepare_texts, spec=spec, domain_text=domain_pddl,
                                       problem_text=problem_pddl)
    left = deadline - time.monotonic()
    if left <= 0:
        await asyncio.to_thread(check_prepared, prepared)  # a malformed text is still a 422
        late = SolveResult(
            outcome=Outcome.TIMEOUT, plan=(), cost=None, config=config, planner_time_s=0.0,
            translate_time_s=0.0, search_time_s=0.0, exit_code=None,
            message="the time limit ran out before the planner started (waiting for a "
                    "planner slot counts against it)",
            stdout="", stderr="")
        return prepared, QualityResult(quality=quality, result=late, optimal=False,
                                       lower_bound=None, runs=(late,))
    loop = asyncio.get_running_loop()
    running = asyncio.Event()

    def planner_running() -> None:  # called on the planner's thread
        loop.call_soon_threadsafe(running.set)

    planning = asyncio.ensure_future(asyncio.to_thread(
        solve_for_quality, prepared.domain_text, prepared.problem_text, quality=quality,
        config=config, limits=replace(limits, time_limit_s=left),
        cancel=cancel, on_running=planner_running))
    try:
        await first_of(running, planning)
        await asyncio.to_thread(check_prepared, prepared)
    except BaseException:
        cancel.set()  # this request's own event: its planner stops, and nothing else uses it
        await asyncio.gather(planning, return_exceptions=True)
        raise
    return prepared, await planning


async def diagnose_outcome(prepared: PreparedProblem, outcome: Outcome
                           ) -> tuple[Diagnostic, ...]:
    """What ``outcome`` says of the task (why no plan exists, for one that is unsolvable)."""
    if outcome is not Outcome.UNSOLVABLE:
        return outcome_diagnostics(prepared.domain_text, prepared.problem_text, outcome)  # no parse
    # Why no plan exists: the task is grounded and analysed, work in proportion to it.
    return await asyncio.to_thread(outcome_diagnostics, prepared.domain_text,
                                   prepared.problem_text, outcome)


def structured_json(spec: DomainSpec | None, prepared: PreparedProblem, plan: tuple[str, ...]
                    ) -> dict[str, Any]:
    """The structured plan of ``plan`` on the prepared task, as JSON (parses the task: sync)."""
    task = parse_task(prepared.domain_text, prepared.problem_text)
    return to_json(structured_plan(task, plan, spec.glossary if spec else None))


def parse_and_validate(spec: DomainSpec | None, domain_pddl: str | None, problem_pddl: str,
                       plan: str | list[str]) -> tuple[PreparedProblem, ValidationResult]:
    """Prepare the texts and validate ``plan`` on them; raises what ``prepare`` raises."""
    prepared = prepare(spec=spec, domain_text=domain_pddl, problem_text=problem_pddl)
    return prepared, validate_texts(prepared.domain_text, prepared.problem_text, plan)
