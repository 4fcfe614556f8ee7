"""``POST /v1/plans``: parse, ``submit_plan`` (app.pipeline.submit), present."""

from __future__ import annotations

from functools import partial

from fastapi import APIRouter, Request, Response

from app.api.deps import CallerDep, IdempotencyKey, ResourcesDep
from app.api.disconnect import cancel_on_disconnect
from app.api.errors import PROBLEMS
from app.api.schemas import PlanOut, PlanRequest
from app.api.views import job_headers, plan_out
from app.pipeline.submit import PlanSubmission, submit_plan

router = APIRouter(prefix="/v1", tags=["plans"])


@router.post("/plans", status_code=200, response_model=PlanOut, response_model_exclude_unset=True,
             responses={202: {"model": PlanOut, "description": "queued for the slow system"},
                        **PROBLEMS})
async def create_plan(body: PlanRequest, request: Request, response: Response,
                      resources: ResourcesDep, caller: CallerDep,
                      idempotency_key: IdempotencyKey = None) -> PlanOut:
    options = body.options
    submission = PlanSubmission(
        tenant=caller.tenant, domain=body.domain, task=body.task, observation=body.observation,
        options=options.model_dump(mode="json"), wait_s=options.wait,
        time_limit_s=options.time_limit,
        webhook_url=str(options.webhook_url) if options.webhook_url else None,
        idempotency_key=idempotency_key)
    submitted = await submit_plan(resources.use_cases, submission, partial(cancel_on_disconnect, request))
    job_headers(response, submitted.job, location=True)
    return plan_out(submitted)
