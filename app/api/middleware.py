"""The app's ASGI middleware, plain ASGI (not ``BaseHTTPMiddleware``) so the app's ``receive`` is
passed through untouched: routes can still see the client hang up (the ``http.disconnect`` a
receive after the body gets) and stop the planner.

``RequestContextMiddleware``: per-request context: request id, access log, HTTP metrics.

``BodyLimitMiddleware``: the request body limit, counted on the bytes that arrive, not only on
``Content-Length``. A chunked upload has no ``Content-Length``; checking the header alone would
let any size through. A declared length over the limit is refused before the body is read;
otherwise the bytes are counted as the route reads them, and the read fails with a 413 the error
handlers turn into a problem-details body.

``HostCheckMiddleware``: under ``DUPLEX_AUTH=none``, every request (API, dashboard, its files,
event streams, ``/docs``, probes) whose ``Host`` is not loopback, ``localhost`` or a name in
``DUPLEX_ALLOWED_HOSTS`` is refused with 421: a web page whose DNS name rebinds to 127.0.0.1
would otherwise call the API as admin from the person's own browser.
"""

from __future__ import annotations

import logging
import time
import uuid

from starlette.datastructures import Headers, MutableHeaders
from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.api.auth import is_allowed_host
from app.api.errors import problem
from app.logging_setup import request_id_var

log = logging.getLogger("duplex.api")


class RequestContextMiddleware:
    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        request_id = (Headers(scope=scope).get("x-request-id") or uuid.uuid4().hex)[:64]
        request_id_var.set(request_id)
        started = time.perf_counter()
        status = 500

        async def send_with_id(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = int(message["status"])
                MutableHeaders(scope=message)["X-Request-ID"] = request_id
            await send(message)

        try:
            await self.app(scope, receive, send_with_id)
        finally:
            elapsed = time.perf_counter() - started
            route = scope.get("route")
            path = getattr(route, "path", "unmatched")
            app = scope.get("app")
            resources = getattr(getattr(app, "state", None), "resources", None)
            if resources is not None:
                resources.metrics.inc("duplex_http_requests_total", "HTTP requests",
                                      method=scope["method"], path=path, status=str(status))
                resources.metrics.observe("duplex_http_request_seconds", "HTTP latency",
                                          elapsed, method=scope["method"], path=path)
            client = scope.get("client")
            # The one access line per request (uvicorn's own is off: it would repeat this).
            log.info("request", extra={"method": scope["method"], "path": scope["path"],
                                       "status": status, "duration_ms": round(elapsed * 1000, 2),
                                       "client": f"{client[0]}:{client[1]}" if client else None})


class BodyLimitMiddleware:
    def __init__(self, app: ASGIApp, *, max_body_bytes: int) -> None:
        self.app = app
        self.max_body_bytes = max_body_bytes

    def _detail(self, size: str) -> str:
        return f"the body is {size} bytes; the limit is {self.max_body_bytes}"

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = Headers(scope=scope).get("content-length")
        if declared is not None and declared.isdigit() and int(declared) > self.max_body_bytes:
            response = problem(413, "payload_too_large", "Payload too large",
                               self._detail(declared), instance=scope.get("path"),
                               headers={"Connection": "close"})
            await response(scope, receive, send)
            return
        received = 0

        async def counted() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_body_bytes:
                    raise HTTPException(413, self._detail(f"more than {self.max_body_bytes}"))
            return message

        await self.app(scope, counted, send)


class HostCheckMiddleware:
    def __init__(self, app: ASGIApp, *, allowed_hosts: frozenset[str]) -> None:
        self.app = app
        self.allowed_hosts = allowed_hosts

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        # No Host at all (HTTP/1.0) is a local tool's request: a browser always sends one.
        hosts = Headers(scope=scope).getlist("host")
        refused = next((h for h in hosts if not is_allowed_host(h, self.allowed_hosts)), None)
        if refused is None:
            await self.app(scope, receive, send)
            return
        response = problem(421, "misdirected_request", "Misdirected request",
                           f"this server runs with DUPLEX_AUTH=none and answers only requests "
                           f"for localhost or a loopback address, not for host '{refused}'; "
                           "add the name to DUPLEX_ALLOWED_HOSTS if it is this machine",
                           instance=scope.get("path"))
        await response(scope, receive, send)
