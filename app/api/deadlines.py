"""Deadlines at the HTTP edge: a client that sends its request slowly is answered 408 and
closed, so a few hundred drip-fed connections cannot hold the server's descriptors.

``DeadlineProtocol`` (uvicorn's httptools protocol, which has no header timeout): a request's
line and headers must arrive within ``DUPLEX_REQUEST_HEAD_TIMEOUT_S`` of the connection or of
the request's first byte, or the connection gets a 408 and is closed; a body still arriving
``BODY_GRACE_S`` after its own deadline closes the connection, whether or not a route reads it.

``BodyDeadlineMiddleware``: the body must be received within ``DUPLEX_REQUEST_BODY_TIMEOUT_S``
of its headers; a route still waiting for it then gets no more, and the client gets a 408
problem-details answer and a close.
"""

from __future__ import annotations

import asyncio
import logging
from typing import Any, ClassVar

from starlette.exceptions import HTTPException
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send
from uvicorn.config import Config
from uvicorn.protocols.http.httptools_impl import STATUS_LINE, HttpToolsProtocol
from uvicorn.protocols.http.httptools_impl import RequestResponseCycle as Cycle
from uvicorn.server import ServerState

from app.api.errors import problem

log = logging.getLogger("duplex.api")

BODY_GRACE_S = 1.0
"""What the connection's body deadline adds to the middleware's: the 408 goes out first."""


def _timeout_problem(part: str, timeout_s: float, path: str | None = None) -> JSONResponse:
    return problem(408, "request_timeout", "Request timeout",
                   f"the request's {part} did not arrive within {timeout_s:g} s",
                   instance=path, headers={"Connection": "close"})


class BodyTimeout(HTTPException):
    """Raised in a route whose body did not arrive in time; its 408 has already been sent."""

    def __init__(self, timeout_s: float) -> None:
        super().__init__(408, f"the request's body did not arrive within {timeout_s:g} s")


class BodyDeadlineMiddleware:
    def __init__(self, app: ASGIApp, *, timeout_s: float) -> None:
        self.app = app
        self.timeout_s = timeout_s

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        deadline = asyncio.get_running_loop().time() + self.timeout_s
        body_done = started = answered = False

        async def guarded_send(message: Message) -> None:
            nonlocal started
            if answered:
                return  # the 408 went out instead of whatever the route makes of its error
            started = started or message["type"] == "http.response.start"
            await send(message)

        async def receive_by_deadline() -> Message:
            nonlocal body_done, answered
            if body_done:  # after the body: the hang-up watch, no deadline
                return await receive()
            try:
                async with asyncio.timeout_at(deadline):
                    message = await receive()
            except TimeoutError:
                if not started:
                    answered = True
                    response = _timeout_problem("body", self.timeout_s, scope.get("path"))
                    await response(scope, receive, send)
                raise BodyTimeout(self.timeout_s) from None
            body_done = message["type"] != "http.request" or not message.get("more_body", False)
            return message

        try:
            await self.app(scope, receive_by_deadline, guarded_send)
        except Exception:
            if not answered:
                raise
            # The route failed because its body never came: that is the answer already sent.


class DeadlineProtocol(HttpToolsProtocol):
    """uvicorn's httptools protocol with a deadline on each request's head and body (make one
    with ``deadline_protocol``)."""

    head_timeout_s: ClassVar[float] = 10.0
    body_timeout_s: ClassVar[float] = 30.0

    def __init__(self, config: Config, server_state: ServerState, app_state: dict[str, Any],
                 _loop: asyncio.AbstractEventLoop | None = None) -> None:
        super().__init__(config, server_state, app_state, _loop)
        self._head_timer: asyncio.TimerHandle | None = None
        self._body_timer: asyncio.TimerHandle | None = None
        self._head_begun = False

    def _cancel_head(self) -> None:
        if self._head_timer is not None:
            self._head_timer.cancel()
            self._head_timer = None

    def _cancel_body(self) -> None:
        if self._body_timer is not None:
            self._body_timer.cancel()
            self._body_timer = None

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        # Also a connection that sends nothing at all: no keep-alive timer runs before its
        # first request.
        self._head_timer = self.loop.call_later(self.head_timeout_s, self._head_expired)

    def connection_lost(self, exc: Exception | None) -> None:
        self._cancel_head()
        self._cancel_body()
        super().connection_lost(exc)

    def on_message_begin(self) -> None:
        super().on_message_begin()
        self._head_begun = True
        if self._head_timer is None:  # a later request on a kept-alive connection
            self._head_timer = self.loop.call_later(self.head_timeout_s, self._head_expired)

    def on_headers_complete(self) -> None:
        self._cancel_head()
        self._head_begun = False
        super().on_headers_complete()

    def _start_asgi_task(self, cycle: Cycle, app: Any) -> None:
        # Armed when the route starts (a pipelined request waits, unread, for the one before).
        self._cancel_body()
        if cycle.more_body:
            self._body_timer = self.loop.call_later(self.body_timeout_s + BODY_GRACE_S,
                                                    self._body_expired)
        super()._start_asgi_task(cycle, app)

    def on_message_complete(self) -> None:
        self._cancel_body()
        super().on_message_complete()

    def _head_expired(self) -> None:
        self._head_timer = None
        if self.transport.is_closing():
            return
        idle = self.cycle is None or self.cycle.response_complete
        if self._head_begun and idle:
            # No route runs to answer: the response is written here, as uvicorn writes its 400.
            response = _timeout_problem("line and headers", self.head_timeout_s)
            content = [STATUS_LINE[408]]
            for name, value in [*self.server_state.default_headers, *response.raw_headers]:
                content.extend([name, b": ", value, b"\r\n"])
            content.extend([b"\r\n", bytes(response.body)])
            self.transport.write(b"".join(content))
        log.info("request head timeout", extra={"client": self._peer()})
        self.transport.close()

    def _body_expired(self) -> None:
        self._body_timer = None
        if not self.transport.is_closing():
            log.info("request body timeout", extra={"client": self._peer()})
            self.transport.close()

    def _peer(self) -> str | None:
        return f"{self.client[0]}:{self.client[1]}" if self.client else None


def deadline_protocol(*, head_timeout_s: float, body_timeout_s: float) -> type[DeadlineProtocol]:
    """The protocol class to give ``uvicorn.run(http=...)``: uvicorn makes one per connection
    and passes it no settings of ours."""
    class Configured(DeadlineProtocol):
        pass

    Configured.head_timeout_s = head_timeout_s
    Configured.body_timeout_s = body_timeout_s
    return Configured
