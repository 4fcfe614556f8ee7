"""``POST /v1/solve`` and ``POST /v1/validate``: the planner and the validator alone."""

from __future__ import annotations

import asyncio
import time

from fastapi import APIRouter, Request

from app.api.deps import CallerDep, ResourcesDep
from app.api.disconnect import cancel_on_disconnect
from app.api.errors import PROBLEMS, APIError
from app.api.schemas import (
    DiagnosticOut,
    SolveRequest,
    SolveResponse,
    ValidateRequest,
    ValidateResponse,
)
from app.pipeline.direct import (
    diagnose_outcome,
    parse_and_validate,
    parse_beside_solve,
    structured_json,
)
from app.pipeline.domains import resolve_domain
from app.pipeline.slots import BusyCount, planner_slot
from app.planning import (
    DomainSpec,
    Outcome,
    UnknownDomainError,
    say_failure,
    say_plan,
    say_unmet_goals,
)
from app.planning.domains import DEFAULT_CONFIG
from app.planning.downward import planner_choices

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


@router.post("/solve", response_model=SolveResponse, response_model_exclude_unset=True)
async def solve_problem(body: SolveRequest, request: Request, resources: ResourcesDep,
                        caller: CallerDep) -> SolveResponse:
    spec = await _domain(resources, caller, body.domain, body.domain_pddl)
    config = body.config or (spec.planner_config if spec is not None else DEFAULT_CONFIG)
    if config not in planner_choices():
        raise APIError(f"unknown config '{config}'; known: {', '.join(planner_choices())}")
    settings = resources.settings
    limits = settings.fast_limits(body.time_limit)
    limit = limits.time_limit_s
    # The request's time limit covers the wait for a planner slot, the parse and the planner.
    deadline = time.monotonic() + limit
    async with (cancel_on_disconnect(request) as cancel,
                planner_slot(resources.fast.planner_slots, within_s=limit,
                             refused=BusyCount(resources.metrics, "solve"))):
        prepared, answered = await parse_beside_solve(
            spec, body.domain_pddl, body.problem_pddl, config=config,
            quality=body.quality, deadline=deadline,
            limits=limits, cancel=cancel)
    result = answered.result
    resources.metrics.observe("duplex_planner_seconds", "Planner wall time",
                              result.planner_time_s, endpoint="solve")
    answer = SolveResponse(
        status=str(result.outcome), plan=list(result.plan),
        # Only a plan is said in words: an empty one that is no plan is not "nothing to do".
        plan_words=(say_plan(spec.glossary, result.plan)
                    if spec and result.outcome is Outcome.SOLVED else None),
        cost=result.cost, lower_bound=answered.lower_bound, optimal=answered.optimal,
        quality=answered.quality, config=result.config,
        planner_time_s=round(result.planner_time_s, 4),
        message=result.message, diagnostics=[DiagnosticOut(**d.to_json()) for d in (
            *prepared.diagnostics, *await diagnose_outcome(prepared, result.outcome))],
    )
    if body.structured:
        # Set only when asked: the answer is served without unset fields, as before.
        answer.structured_plan = (
            await asyncio.to_thread(structured_json, spec, prepared, result.plan)
            if result.outcome is Outcome.SOLVED else None)
    return answer


@router.post("/validate", response_model=ValidateResponse)
async def validate_plan(body: ValidateRequest, resources: ResourcesDep,
                        caller: CallerDep) -> ValidateResponse:
    spec = await _domain(resources, caller, body.domain, body.domain_pddl)
    plan = body.plan if isinstance(body.plan, str) else list(body.plan)
    # Parsed in the thread too: a megabyte of PDDL would hold the event loop for seconds.
    prepared, verdict = await asyncio.to_thread(parse_and_validate, spec, body.domain_pddl,
                                                body.problem_pddl, plan)
    explanation = None
    if spec is not None and verdict.failed_step is not None:
        explanation = say_failure(spec.glossary, verdict.failed_step, verdict.unsatisfied)
    elif spec is not None and verdict.unmet_goals:
        explanation = say_unmet_goals(spec.glossary, verdict.unmet_goals)
    return ValidateResponse(**{**verdict.to_json(), "plan_form": str(verdict.plan_form)},
                            explanation=explanation,
                            diagnostics=[DiagnosticOut(**d.to_json()) for d in prepared.diagnostics])
