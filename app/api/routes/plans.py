"""``POST /v1/plans``: parse, ``submit_plan`` (app.pipeline.submit), present."""

from __future__ import annotations

from functools import partial

from fastapi import APIRouter, Request, Response
from fastapi.exceptions import RequestValidationError
from pydantic import HttpUrl

from app.api.deps import CallerDep, IdempotencyKey, ResourcesDep
from app.api.disconnect import cancel_on_disconnect
from app.api.errors import PROBLEMS
from app.api.schemas import PlanOut, PlanRequest
from app.api.views import job_headers, plan_out
from app.config import Settings
from app.pipeline.submit import PlanSubmission, submit_plan
from app.webhooks.address import url_refusal

router = APIRouter(prefix="/v1", tags=["plans"])


def _check_webhook(url: HttpUrl | None, settings: Settings) -> None:
    """Refuse what the URL alone decides (a literal address, credentials) under this server's
    webhook policy, as the schema's own errors read; a host name is checked at delivery."""
    reason = None if url is None else url_refusal(str(url), settings.webhook_policy())
    if reason is not None:
        raise RequestValidationError([{"loc": ("body", "options", "webhook_url"),
                                       "msg": f"Value error, {reason}", "type": "value_error"}])


@router.post("/plans", status_code=200, response_model=PlanOut, response_model_exclude_unset=True,
             responses={202: {"model": PlanOut, "description": "queued for the slow system"},
                        **PROBLEMS})
async def create_plan(body: PlanRequest, request: Request, response: Response,
                      resources: ResourcesDep, caller: CallerDep,
                      idempotency_key: IdempotencyKey = None) -> PlanOut:
    options = body.options
    _check_webhook(options.webhook_url, resources.settings)
    submission = PlanSubmission(
        tenant=caller.tenant, domain=body.domain, task=body.task, observation=body.observation,
        options=options.model_dump(mode="json"), wait_s=options.wait,
        time_limit_s=options.time_limit,
        webhook_url=str(options.webhook_url) if options.webhook_url else None,
        idempotency_key=idempotency_key)
    submitted = await submit_plan(resources.use_cases, submission, partial(cancel_on_disconnect, request))
    job_headers(response, submitted.job, location=True)
    return plan_out(submitted)
