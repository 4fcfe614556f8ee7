"""``POST /v1/solve`` and ``POST /v1/validate``: the planner and the validator alone."""

from __future__ import annotations

import asyncio

from fastapi import APIRouter, Request

from app.api.deps import CallerDep, ResourcesDep
from app.api.disconnect import cancel_on_disconnect
from app.api.errors import APIError
from app.api.schemas import SolveRequest, SolveResponse, ValidateRequest, ValidateResponse
from app.pipeline.domains import find_domain
from app.planning.domain_spec import DomainSpec
from app.planning.render import say_failure, say_plan, say_unmet_goals
from app.planning.solve import SolverLimits, available_configs, solve
from app.planning.validate import validate_texts
from app.problem_input import PreparedProblem, UnknownDomainError, prepare

router = APIRouter(prefix="/v1", tags=["planner"])


async def _prepare(resources: ResourcesDep, caller: CallerDep,
                   domain: str | None, domain_pddl: str | None, problem: str
                   ) -> tuple[PreparedProblem, DomainSpec | None]:
    if (domain is None) == (domain_pddl is None):
        raise APIError("send exactly one of 'domain' (an id) and 'domain_pddl'")
    spec = None
    if domain is not None:
        spec = await find_domain(resources.sessions, resources.library, domain_id=domain,
                                 tenant=caller.tenant)
        if spec is None:
            raise UnknownDomainError(f"unknown domain '{domain}'")
    return prepare(spec=spec, domain_text=domain_pddl, problem_text=problem), spec


@router.post("/solve", response_model=SolveResponse)
async def solve_problem(body: SolveRequest, request: Request, resources: ResourcesDep,
                        caller: CallerDep) -> SolveResponse:
    prepared, spec = await _prepare(resources, caller, body.domain, body.domain_pddl,
                                    body.problem_pddl)
    config = body.config or prepared.default_config
    if config not in available_configs():
        raise APIError(f"unknown config '{config}'; known: {', '.join(available_configs())}")
    settings = resources.settings
    limit = min(body.time_limit or settings.fast_planner_time_limit_s,
                settings.max_request_planner_time_limit_s)
    async with cancel_on_disconnect(request) as cancel, resources.fast.planner_slots:
        result = await asyncio.to_thread(
            solve, prepared.domain_text, prepared.problem_text, config=config,
            limits=SolverLimits(time_limit_s=limit,
                                memory_limit_mb=settings.planner_memory_limit_mb),
            cancel=cancel)
    resources.metrics.observe("duplex_planner_seconds", "Planner wall time",
                              result.planner_time_s, endpoint="solve")
    return SolveResponse(
        status=str(result.outcome), plan=list(result.plan),
        plan_words=say_plan(spec.glossary, result.plan) if spec else None,
        cost=result.cost, config=result.config, planner_time_s=round(result.planner_time_s, 4),
        message=result.message, diagnostics=[d.to_json() for d in prepared.diagnostics],
    )


@router.post("/validate", response_model=ValidateResponse)
async def validate_plan(body: ValidateRequest, resources: ResourcesDep,
                        caller: CallerDep) -> ValidateResponse:
    prepared, spec = await _prepare(resources, caller, body.domain, body.domain_pddl,
                                    body.problem_pddl)
    plan = body.plan if isinstance(body.plan, str) else list(body.plan)
    verdict = await asyncio.to_thread(validate_texts, prepared.domain_text,
                                      prepared.problem_text, plan)
    explanation = None
    if spec is not None and verdict.failed_step is not None:
        explanation = say_failure(spec.glossary, verdict.failed_step, verdict.unsatisfied)
    elif spec is not None and verdict.unmet_goals:
        explanation = say_unmet_goals(spec.glossary, verdict.unmet_goals)
    return ValidateResponse(**verdict.to_json(), explanation=explanation,
                            diagnostics=[d.to_json() for d in prepared.diagnostics])
