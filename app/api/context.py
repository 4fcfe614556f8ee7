"""Per-request context as plain ASGI middleware: request id, access log, HTTP metrics.

Plain ASGI (not ``BaseHTTPMiddleware``) so the app's ``receive`` is passed through untouched:
routes can still see the client hang up (``request.is_disconnected``) and stop the planner.
"""

from __future__ import annotations

import logging
import time
import uuid

from starlette.datastructures import Headers, MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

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
