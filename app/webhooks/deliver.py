"""Job-completion webhooks: HMAC-SHA256-signed JSON (``app.webhooks.signature``), retried with
backoff, each try recorded and signed afresh.

A try goes only to addresses the policy allows (``app.webhooks.address``): ``CheckedBackend``
resolves the host once, checks every address it got, and dials a checked one. A try has one
deadline for all of it (resolving, connecting, sending, the status and the first few KB of the
answer) and reads no more of the answer than that: a receiver cannot hold a try open or fill the
memory. Deliveries use httpcore directly, whose network backend is public API (httpx offers no
way to hand its transport one).
"""

from __future__ import annotations

import asyncio
import hashlib
import ipaddress
import json
import socket
import ssl
from collections.abc import Awaitable, Callable, Iterable
from dataclasses import dataclass
from typing import Any

import httpcore
import httpx
from sqlalchemy.ext.asyncio import AsyncSession, async_sessionmaker

from app.db import repo
from app.outcomes import ExecutionState
from app.webhooks.address import (
    AddressPolicy,
    IPAddress,
    WebhookRefused,
    literal_address,
    refusal_text,
    url_refusal,
)
from app.webhooks.signature import signature_headers

MAX_DELIVERIES = 4
BACKOFF_S = (0.5, 2.0, 8.0)
MAX_RESPONSE_BYTES = 4096
"""A try stops reading the answer once this much of its body has come (one network read brings
at most 64 KB): the status is what counts, and the rest is the receiver's to make endless."""
USER_AGENT = "duplex-webhook/1"

# Errors that end one try and leave the next to a retry (httpcore's have no common base).
_TRY_ERRORS = (httpcore.NetworkError, httpcore.ProtocolError, httpcore.UnsupportedProtocol,
               httpcore.ProxyError, httpx.InvalidURL)


class CheckedBackend(httpcore.AsyncNetworkBackend):
    """A network backend that connects only where the address policy allows.

    It resolves the host itself, refuses it when any of its addresses is refused, and connects
    to a checked address, so no second lookup can answer otherwise (DNS rebinding). httpcore
    still uses the URL's host for the Host header, the TLS server name and the certificate check.
    """

    def __init__(self, policy: AddressPolicy,
                 inner: httpcore.AsyncNetworkBackend | None = None) -> None:
        self._policy = policy
        self._inner = inner or httpcore.AnyIOBackend()

    async def checked_addresses(self, host: str, port: int) -> list[IPAddress]:
        """Every address ``host`` stands for or resolves to, each allowed by the policy. Raises
        WebhookRefused for the first one it refuses, httpcore.ConnectError when there is none."""
        literal = literal_address(host)
        if literal is not None:
            addresses = [literal]
        else:
            try:
                infos = await asyncio.get_running_loop().getaddrinfo(
                    host, port, type=socket.SOCK_STREAM)
            except (OSError, UnicodeError) as exc:
                raise httpcore.ConnectError(f"cannot resolve {host}: {exc}") from exc
            addresses = list(dict.fromkeys(ipaddress.ip_address(info[4][0]) for info in infos))
        for address in addresses:
            kind = self._policy.refusal(address, host=host)
            if kind is not None:
                raise WebhookRefused(refusal_text(address, kind,
                                                  host=None if literal else host))
        if not addresses:
            raise httpcore.ConnectError(f"{host} resolves to no address")
        return addresses

    async def connect_tcp(self, host: str, port: int, timeout: float | None = None,
                          local_address: str | None = None,
                          socket_options: Iterable[httpcore.SOCKET_OPTION] | None = None,
                          ) -> httpcore.AsyncNetworkStream:
        failure: Exception | None = None
        for address in await self.checked_addresses(host, port):
            try:
                return await self._inner.connect_tcp(
                    str(address), port, timeout=timeout, local_address=local_address,
                    socket_options=socket_options)
            except (httpcore.ConnectError, httpcore.ConnectTimeout) as exc:
                failure = exc  # the host's next address may answer
        assert failure is not None  # checked_addresses returns at least one address
        raise failure

    async def connect_unix_socket(self, path: str, timeout: float | None = None,
                                  socket_options: Iterable[httpcore.SOCKET_OPTION] | None = None,
                                  ) -> httpcore.AsyncNetworkStream:
        raise WebhookRefused("webhooks are not delivered over Unix sockets")

    async def sleep(self, seconds: float) -> None:
        await self._inner.sleep(seconds)


def connection_pool(policy: AddressPolicy, *, ssl_context: ssl.SSLContext | None = None,
                    backend: httpcore.AsyncNetworkBackend | None = None,
                    ) -> httpcore.AsyncConnectionPool:
    """The pool webhook tries go through: every connection is opened by a ``CheckedBackend``
    (around ``backend``, AnyIO's by default). Certificates are checked against httpx's CA
    bundle, or ``SSL_CERT_FILE``/``SSL_CERT_DIR`` where set."""
    return httpcore.AsyncConnectionPool(
        ssl_context=ssl_context or httpx.create_ssl_context(),
        max_connections=100, max_keepalive_connections=20, keepalive_expiry=5.0,
        network_backend=CheckedBackend(policy, backend),
    )


@dataclass(frozen=True)
class WebhookSender:
    """How a process delivers webhooks: its checked connections and the limits of each try."""

    pool: httpcore.AsyncConnectionPool
    policy: AddressPolicy
    deadline_s: float
    """One try's whole time, from resolving the host to the first bytes of the answer."""
    default_secret: str | None = None
    """Signs a job's deliveries when the job has no secret of its own."""

    @classmethod
    def open(cls, policy: AddressPolicy, *, deadline_s: float,
             default_secret: str | None = None) -> WebhookSender:
        return cls(connection_pool(policy), policy, deadline_s, default_secret)

    async def aclose(self) -> None:
        await self.pool.aclose()


@dataclass(frozen=True)
class TryResult:
    """What one delivery try came to: a status, or why there is none."""

    status_code: int | None = None
    error: str | None = None
    refused: bool = False
    """The address policy refused the URL: a retry would be refused again."""


async def send_once(sender: WebhookSender, url: str, body: bytes,
                    headers: dict[str, str]) -> TryResult:
    """Make one try: POST ``body`` to ``url`` and read the status and at most
    ``MAX_RESPONSE_BYTES`` of the answer, all within the sender's deadline."""
    refusal = url_refusal(url, sender.policy)
    if refusal is not None:
        return TryResult(error=f"refused: {refusal}", refused=True)
    status: int | None = None
    try:
        target = httpx.URL(url)
        # httpcore would write an IPv6 host into the Host header without its brackets.
        headers = {**headers, "Host": target.netloc.decode("ascii")}
        request_url = httpcore.URL(scheme=target.raw_scheme, host=target.raw_host,
                                   port=target.port, target=target.raw_path)
        phases = dict.fromkeys(("connect", "read", "write", "pool"), sender.deadline_s)
        async with (
            asyncio.timeout(sender.deadline_s),
            sender.pool.stream("POST", request_url, headers=list(headers.items()), content=body,
                               extensions={"timeout": phases}) as response,
        ):
            status = response.status
            received = 0
            async for chunk in response.aiter_stream():
                received += len(chunk)
                if received >= MAX_RESPONSE_BYTES:
                    break  # closing an unfinished answer closes its connection
    except WebhookRefused as exc:
        return TryResult(error=f"refused: {exc}", refused=True)
    except (TimeoutError, httpcore.TimeoutException):
        stalled = f" (status {status} came, then the answer stalled)" if status else ""
        return TryResult(error=f"timeout: the try took longer than its {sender.deadline_s:g} s "
                               f"deadline{stalled}")
    except _TRY_ERRORS as exc:
        return TryResult(error=f"{type(exc).__name__}: {exc}")
    return TryResult(status_code=status)


IMPROVEMENT_EVENTS = frozenset({"job.plan_improved", "job.plan_proposed"})
"""Sent by a job's background improvement (``app.pipeline.improve``), with the plan's quality."""


def job_payload(job: Any, event: str | None = None) -> dict[str, Any]:
    """The delivery's body: ``event`` when given (an improvement's, with the plan's revision,
    lower bound, proof and any proposal); else ``job.replanned`` (with the progress record) once
    an execution report replanned the job, ``job.replan_failed`` when that replan found no plan,
    else ``job.finished``."""
    progress = getattr(job, "progress", None)
    extra: dict[str, Any] = {}
    if event in IMPROVEMENT_EVENTS:
        extra = {"plan_revision": job.plan_revision, "lower_bound": job.plan_lower_bound,
                 "optimal": job.plan_optimal, "proposed_plan": job.proposed_plan}
    elif event is None and isinstance(progress, dict) and progress.get("replanned"):
        extra = {"progress": {k: v for k, v in progress.items() if k != "report"}}
        failed = progress.get("outcome") == str(ExecutionState.REPLAN_FAILED)
        event = "job.replan_failed" if failed else "job.replanned"
    return {
        **extra,
        "event": event or "job.finished",
        "job_id": job.id,
        "status": str(job.status),
        "system": str(job.system) if job.system else None,
        "failure_reason": job.failure_reason,
        "plan": job.plan,
        "plan_cost": job.plan_cost,
        "rounds_used": job.rounds_used,
    }


async def deliver(sessions: async_sessionmaker[AsyncSession], sender: WebhookSender,
                  job_id: str, *, event: str | None = None,
                  sleep: Callable[[float], Awaitable[object]] = asyncio.sleep) -> bool:
    """Deliver the job's webhook, if it has one (``event``: as ``job_payload``'s). Returns
    True when a delivery got a 2xx."""
    async with sessions() as session:
        job = await repo.load_job(session, job_id=job_id)
    if job is None or not job.webhook_url:
        return False
    body = json.dumps(job_payload(job, event), separators=(",", ":"), sort_keys=True).encode()
    secret = job.webhook_secret or sender.default_secret
    for attempt_no in range(1, MAX_DELIVERIES + 1):
        headers = {"Content-Type": "application/json", "User-Agent": USER_AGENT,
                   "X-Duplex-Job": job.id}
        if secret:
            # No secret, no signature: an HMAC under an empty key would look verifiable and is
            # not. Each try is signed at its own time, so a retry is fresh to the receiver.
            headers |= signature_headers(secret, body)
        result = await send_once(sender, job.webhook_url, body, headers)
        async with sessions() as session:
            await repo.add_webhook_delivery(session, job_id=job.id, url=job.webhook_url,
                                            attempt_no=attempt_no,
                                            status_code=result.status_code, error=result.error,
                                            payload_sha256=hashlib.sha256(body).hexdigest())
            await session.commit()
        status = result.status_code
        if status is not None and 200 <= status < 300:
            return True
        if result.refused or (status is not None and 400 <= status < 500 and status != 429):
            return False
        if attempt_no < MAX_DELIVERIES:
            await sleep(BACKOFF_S[min(attempt_no - 1, len(BACKOFF_S) - 1)])
    return False
