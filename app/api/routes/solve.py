"""``POST /v1/solve`` and ``POST /v1/validate``: the planner and the validator alone."""

from __future__ import annotations

import asyncio
import threading
import time
from typing import Any

from fastapi import APIRouter, Request

from app.api.deps import CallerDep, ResourcesDep
from app.api.disconnect import cancel_on_disconnect
from app.api.errors import PROBLEMS, APIError, PlannerBusy
from app.api.schemas import (
    DiagnosticOut,
    SolveRequest,
    SolveResponse,
    ValidateRequest,
    ValidateResponse,
)
from app.pipeline.domains import resolve_domain
from app.pipeline.fast import NoPlannerSlotError, first_of, planner_slot
from app.planning import (
    Diagnostic,
    DomainSpec,
    Outcome,
    PreparedProblem,
    SolveResult,
    SolverLimits,
    UnknownDomainError,
    ValidationResult,
    prepare,
    say_failure,
    say_plan,
    say_unmet_goals,
    validate_texts,
)
from app.planning.diagnose import outcome_diagnostics
from app.planning.domains import DEFAULT_CONFIG
from app.planning.downward.portfolio import planner_choices, solve_with
from app.planning.export import structured_plan, to_json
from app.planning.model.pddl import parse_task
from app.planning.problem import check_prepared, prepare_texts

router = APIRouter(prefix="/v1", tags=["planner"], responses=PROBLEMS)


async def _domain(resources: ResourcesDep, caller: CallerDep, domain: str | None,
                  domain_pddl: str | None) -> DomainSpec | None:
    """The domain chosen by id (None when the client sent its PDDL); nothing is parsed here."""
    if (domain is None) == (domain_pddl is None):
        raise APIError("send exactly one of 'domain' (an id) and 'domain_pddl'")
    if domain is None:
        return None
    spec = await resolve_domain(resources.sessions, resources.library, domain_id=domain,
                                tenant=caller.tenant)
    if spec is None:
        raise UnknownDomainError(f"unknown domain '{domain}'")
    return spec


async def _parse_beside_solve(
    spec: DomainSpec | None, domain_pddl: str | None, problem_pddl: str, *, config: str,
    deadline: float, memory_limit_mb: int, cancel: threading.Event,
) -> tuple[PreparedProblem, SolveResult]:
    """Plan in what is left of the request's time limit, which ends at ``deadline``
    (``time.monotonic``), while the texts are parsed beside the planner (the parse was the whole
    gap between this route and ``solve()``, 58 ms on a large task: perf/RESULTS.md). A parse
    error is the answer, and stops the planner.

    The parse starts once the planner runs in its own process: beside the planner's start it
    held the GIL that the planner's thread needs to write the task and hand it over, at every
    switch (17 ms of a visitall 12x12 answer, perf/RESULTS.md round 4)."""
    prepared = await asyncio.to_thread(prepare_texts, spec=spec, domain_text=domain_pddl,
                                       problem_text=problem_pddl)
    left = deadline - time.monotonic()
    if left <= 0:
        await asyncio.to_thread(check_prepared, prepared)  # a malformed text is still a 422
        return prepared, SolveResult(
            outcome=Outcome.TIMEOUT, plan=(), cost=None, config=config, planner_time_s=0.0,
            translate_time_s=0.0, search_time_s=0.0, exit_code=None,
            message="the time limit ran out before the planner started (waiting for a "
                    "planner slot counts against it)",
            stdout="", stderr="")
    loop = asyncio.get_running_loop()
    running = asyncio.Event()

    def planner_running() -> None:  # called on the planner's thread
        loop.call_soon_threadsafe(running.set)

    planning = asyncio.ensure_future(asyncio.to_thread(
        solve_with, prepared.domain_text, prepared.problem_text, config=config,
        limits=SolverLimits(time_limit_s=left, memory_limit_mb=memory_limit_mb), cancel=cancel,
        on_running=planner_running))
    try:
        await first_of(running, planning)
        await asyncio.to_thread(check_prepared, prepared)
    except BaseException:
        cancel.set()  # this request's own event: its planner stops, and nothing else uses it
        await asyncio.gather(planning, return_exceptions=True)
        raise
    return prepared, await planning


@router.post("/solve", response_model=SolveResponse, response_model_exclude_unset=True)
async def solve_problem(body: SolveRequest, request: Request, resources: ResourcesDep,
                        caller: CallerDep) -> SolveResponse:
    spec = await _domain(resources, caller, body.domain, body.domain_pddl)
    config = body.config or (spec.planner_config if spec is not None else DEFAULT_CONFIG)
    if config not in planner_choices():
        raise APIError(f"unknown config '{config}'; known: {', '.join(planner_choices())}")
    settings = resources.settings
    limit = settings.fast_planner_limit_s(body.time_limit)
    # The request's time limit covers the wait for a planner slot, the parse and the planner.
    deadline = time.monotonic() + limit
    async with cancel_on_disconnect(request) as cancel:
        try:
            async with planner_slot(resources.fast.planner_slots, within_s=limit):
                prepared, result = await _parse_beside_solve(
                    spec, body.domain_pddl, body.problem_pddl, config=config, deadline=deadline,
                    memory_limit_mb=settings.planner_memory_limit_mb, cancel=cancel)
        except NoPlannerSlotError as exc:
            resources.metrics.inc("duplex_planner_busy_total",
                                  "Requests refused because no planner slot came free",
                                  endpoint="solve")
            raise PlannerBusy.after(limit) from exc
    resources.metrics.observe("duplex_planner_seconds", "Planner wall time",
                              result.planner_time_s, endpoint="solve")
    answer = SolveResponse(
        status=str(result.outcome), plan=list(result.plan),
        # Only a plan is said in words: an empty one that is no plan is not "nothing to do".
        plan_words=(say_plan(spec.glossary, result.plan)
                    if spec and result.outcome is Outcome.SOLVED else None),
        cost=result.cost, config=result.config, planner_time_s=round(result.planner_time_s, 4),
        message=result.message, diagnostics=[DiagnosticOut(**d.to_json()) for d in (
            *prepared.diagnostics, *await _outcome_diagnostics(prepared, result.outcome))],
    )
    if body.structured:
        # Set only when asked: the answer is served without unset fields, as before.
        answer.structured_plan = (
            await asyncio.to_thread(_structured, spec, prepared, result.plan)
            if result.outcome is Outcome.SOLVED else None)
    return answer


async def _outcome_diagnostics(prepared: PreparedProblem, outcome: Outcome
                               ) -> tuple[Diagnostic, ...]:
    if outcome is not Outcome.UNSOLVABLE:
        return outcome_diagnostics(prepared.domain_text, prepared.problem_text, outcome)  # no parse
    # Why no plan exists: the task is grounded and analysed, work in proportion to it.
    return await asyncio.to_thread(outcome_diagnostics, prepared.domain_text,
                                   prepared.problem_text, outcome)


def _structured(spec: DomainSpec | None, prepared: PreparedProblem, plan: tuple[str, ...]
                ) -> dict[str, Any]:
    task = parse_task(prepared.domain_text, prepared.problem_text)
    return to_json(structured_plan(task, plan, spec.glossary if spec else None))


def _parse_and_validate(spec: DomainSpec | None, domain_pddl: str | None, problem_pddl: str,
                        plan: str | list[str]) -> tuple[PreparedProblem, ValidationResult]:
    prepared = prepare(spec=spec, domain_text=domain_pddl, problem_text=problem_pddl)
    return prepared, validate_texts(prepared.domain_text, prepared.problem_text, plan)


@router.post("/validate", response_model=ValidateResponse)
async def validate_plan(body: ValidateRequest, resources: ResourcesDep,
                        caller: CallerDep) -> ValidateResponse:
    spec = await _domain(resources, caller, body.domain, body.domain_pddl)
    plan = body.plan if isinstance(body.plan, str) else list(body.plan)
    # Parsed in the thread too: a megabyte of PDDL would hold the event loop for seconds.
    prepared, verdict = await asyncio.to_thread(_parse_and_validate, spec, body.domain_pddl,
                                                body.problem_pddl, plan)
    explanation = None
    if spec is not None and verdict.failed_step is not None:
        explanation = say_failure(spec.glossary, verdict.failed_step, verdict.unsatisfied)
    elif spec is not None and verdict.unmet_goals:
        explanation = say_unmet_goals(spec.glossary, verdict.unmet_goals)
    return ValidateResponse(**{**verdict.to_json(), "plan_form": str(verdict.plan_form)},
                            explanation=explanation,
                            diagnostics=[DiagnosticOut(**d.to_json()) for d in prepared.diagnostics])
