"""The request body limit, counted on the bytes that arrive, not only on ``Content-Length``.

A chunked upload has no ``Content-Length``; checking the header alone would let any size
through. A declared length over the limit is refused before the body is read; otherwise the
bytes are counted as the route reads them, and the read fails with a 413 the error handlers turn
into a problem-details body.
"""

from __future__ import annotations

from starlette.datastructures import Headers
from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.api.errors import problem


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
