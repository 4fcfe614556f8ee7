"""Job-completion webhooks: HMAC-SHA256-signed JSON (``app.webhook_signature``), retried with
backoff, each try recorded and signed afresh."""

from __future__ import annotations

import asyncio
import hashlib
import json
from typing import Any

import httpx
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db import repo
from app.webhook_signature import signature_headers

MAX_DELIVERIES = 4
BACKOFF_S = (0.5, 2.0, 8.0)


def job_payload(job: Any) -> dict[str, Any]:
    return {
        "event": "job.finished",
        "job_id": job.id,
        "status": str(job.status),
        "system": str(job.system) if job.system else None,
        "failure_reason": job.failure_reason,
        "plan": job.plan,
        "plan_cost": job.plan_cost,
        "rounds_used": job.rounds_used,
    }


async def deliver(sessions: async_sessionmaker[AsyncSession], http: httpx.AsyncClient,
                  job_id: str, *, default_secret: str | None,
                  sleep: Any = asyncio.sleep) -> bool:
    """Deliver the job's webhook, if it has one. Returns True when a delivery got a 2xx."""
    async with sessions() as session:
        job = await repo.load_job(session, job_id=job_id)
    if job is None or not job.webhook_url:
        return False
    body = json.dumps(job_payload(job), separators=(",", ":"), sort_keys=True).encode()
    secret = job.webhook_secret or default_secret
    for attempt_no in range(1, MAX_DELIVERIES + 1):
        headers = {"Content-Type": "application/json", "X-Duplex-Job": job.id}
        if secret:
            # No secret, no signature: an HMAC under an empty key would look verifiable and is
            # not. Each try is signed at its own time, so a retry is fresh to the receiver.
            headers |= signature_headers(secret, body)
        status: int | None = None
        error: str | None = None
        try:
            response = await http.post(job.webhook_url, content=body, headers=headers,
                                       timeout=10.0)
            status = response.status_code
        except httpx.HTTPError as exc:
            error = f"{type(exc).__name__}: {exc}"
        async with sessions() as session:
            await repo.add_webhook_delivery(session, job_id=job.id, url=job.webhook_url,
                                            attempt_no=attempt_no, status_code=status,
                                            error=error,
                                            payload_sha256=hashlib.sha256(body).hexdigest())
            await session.commit()
        if status is not None and 200 <= status < 300:
            return True
        if status is not None and 400 <= status < 500 and status != 429:
            return False
        if attempt_no < MAX_DELIVERIES:
            await sleep(BACKOFF_S[min(attempt_no - 1, len(BACKOFF_S) - 1)])
    return False
