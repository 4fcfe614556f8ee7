"""A keep-alive HTTP/1.1 transport for plain-HTTP LLM servers, under httpx's client API.

httpx's default transport (httpcore on anyio) spends about 3.5 ms of CPU on one chat
completion to a loopback server here, where the socket round trip is 0.65 ms: a third of the
``POST /v1/plans`` overhead target (perf/RESULTS.md, round 4). This transport replaces only
the wire, so the LLM client, its retries and its error handling stay as they are: asyncio
streams, httptools' C parser (uvicorn's), one request at a time on each pooled connection.

- ``https`` URLs go to httpx's own transport (its TLS settings, certificates and HTTP/2).
- Failures raise httpx's own exceptions (``ConnectError``, ``ReadTimeout``,
  ``RemoteProtocolError`` ...), with the phase timeouts httpx's ``timeout`` sets.
- A pooled connection the server has closed is seen closed before it is used again and
  dropped; one closed just as a request goes out fails that request, which is never sent
  twice here (the server may have read it: a chat completion is not idempotent). The LLM
  client retries it as the transient fault it is, as under httpcore.
- An answer's body is bounded (``max_response_bytes``): a server cannot make the service hold
  more than that.
- The ``trace`` extension hears ``http11.send_request_body.complete`` once the request is
  written, as from httpcore, so a caller can start work once the model has the request.

``open_llm_http`` picks this transport, unless the environment names a proxy: httpx then
routes through it as before.
"""

from __future__ import annotations

import asyncio
import time
import urllib.request
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import Any

import httptools
import httpx

MAX_RESPONSE_BYTES = 32 * 1024 * 1024
"""An answer's body beyond this is refused: a bounded completion is kilobytes."""
MAX_HEAD_BYTES = 64 * 1024
"""A status line and headers beyond this are refused."""
IDLE_S = 4.0
"""How long an idle connection is kept: under the 5 s keep-alive of uvicorn and llama.cpp, so
the server is not the one to close it mid-reuse."""
MAX_IDLE_PER_ORIGIN = 16
READ_CHUNK = 64 * 1024
_NO_BODY_STATUSES = frozenset({204, 304})

Trace = Callable[[str, dict[str, Any]], Awaitable[None]]


@dataclass
class _Connection:
    reader: asyncio.StreamReader
    writer: asyncio.StreamWriter
    idle_since: float = 0.0

    def usable(self, now: float) -> bool:
        """Whether a pooled connection may carry another request: open on both ends and not
        idle for so long that the server may be closing it."""
        return (not self.writer.is_closing() and not self.reader.at_eof()
                and now - self.idle_since < IDLE_S)

    def close(self) -> None:
        self.writer.close()


@dataclass
class _Answer:
    """httptools' callbacks: one response as it is parsed."""

    limit: int
    parser: httptools.HttpResponseParser | None = None
    """Set once made: it answers status and keep-alive only inside its callbacks (the head's
    are final: llhttp's answer is the same at the message's end)."""
    status: int = 0
    keep_alive: bool = False
    status_phrase: bytes = b""
    headers: list[tuple[bytes, bytes]] = field(default_factory=list)
    body: list[bytes] = field(default_factory=list)
    size: int = 0
    head_done: bool = False
    done: bool = False
    too_large: bool = False

    def on_message_begin(self) -> None:
        # A 1xx interim answer ends as a message of its own; the real one starts afresh.
        self.status_phrase, self.headers, self.body, self.size = b"", [], [], 0
        self.head_done = self.done = False

    def on_status(self, phrase: bytes) -> None:
        self.status_phrase += phrase

    def on_header(self, name: bytes, value: bytes) -> None:
        self.headers.append((name, value))

    def on_headers_complete(self) -> None:
        self.head_done = True
        if self.parser is not None:
            self.status = self.parser.get_status_code()
            self.keep_alive = self.parser.should_keep_alive()

    def on_body(self, data: bytes) -> None:
        self.size += len(data)
        if self.size > self.limit:
            self.too_large = True
        else:
            self.body.append(data)

    def on_message_complete(self) -> None:
        self.done = True

    def framed(self) -> bool:
        """Whether the body's end is marked (a length or chunks) rather than the close."""
        names = {name.lower() for name, _ in self.headers}
        return b"content-length" in names or b"transfer-encoding" in names


class KeepAliveTransport(httpx.AsyncBaseTransport):
    """Plain-HTTP requests on pooled keep-alive connections; the rest to ``fallback``."""

    def __init__(self, *, fallback: httpx.AsyncBaseTransport | None = None,
                 max_response_bytes: int = MAX_RESPONSE_BYTES) -> None:
        self._fallback = fallback if fallback is not None else httpx.AsyncHTTPTransport()
        self._max_response_bytes = max_response_bytes
        self._idle: dict[tuple[str, int], list[_Connection]] = {}

    async def handle_async_request(self, request: httpx.Request) -> httpx.Response:
        if request.url.scheme != "http":
            return await self._fallback.handle_async_request(request)
        timeouts: dict[str, float | None] = request.extensions.get("timeout", {})
        trace: Trace | None = request.extensions.get("trace")
        origin = (request.url.host, request.url.port or 80)
        message = _message(request, await request.aread())
        connection = self._pooled(origin)
        if connection is None:
            connection = await _connect(origin, request, timeouts.get("connect"))
        return await self._exchange(connection, origin, request, message, timeouts, trace)

    async def aclose(self) -> None:
        for connections in self._idle.values():
            for connection in connections:
                connection.close()
        self._idle.clear()
        await self._fallback.aclose()

    def _pooled(self, origin: tuple[str, int]) -> _Connection | None:
        connections = self._idle.get(origin)
        now = time.monotonic()
        while connections:
            connection = connections.pop()
            if connection.usable(now):
                return connection
            connection.close()
        return None

    def _keep(self, origin: tuple[str, int], connection: _Connection) -> None:
        connections = self._idle.setdefault(origin, [])
        if len(connections) >= MAX_IDLE_PER_ORIGIN:
            connection.close()
            return
        connection.idle_since = time.monotonic()
        connections.append(connection)

    async def _exchange(self, connection: _Connection, origin: tuple[str, int],
                        request: httpx.Request, message: bytes,
                        timeouts: dict[str, float | None], trace: Trace | None
                        ) -> httpx.Response:
        """Send ``message`` and read the answer; the connection goes back to the pool when
        both ends keep it alive, and is closed on anything else (cancellation included)."""
        kept = False
        try:
            answer, keep_alive = await self._send_and_read(connection, request, message,
                                                           timeouts, trace)
            if keep_alive:
                self._keep(origin, connection)
                kept = True
            return answer
        finally:
            if not kept:
                connection.close()

    async def _send_and_read(self, connection: _Connection, request: httpx.Request,
                             message: bytes, timeouts: dict[str, float | None],
                             trace: Trace | None) -> tuple[httpx.Response, bool]:
        try:
            connection.writer.write(message)
            async with asyncio.timeout(timeouts.get("write")):
                await connection.writer.drain()
        except TimeoutError:
            raise httpx.WriteTimeout("timed out sending the request", request=request) from None
        except OSError as exc:
            raise httpx.WriteError(_said(exc), request=request) from exc
        if trace is not None:
            await trace("http11.send_request_body.complete", {"request": request})
        answer = _Answer(self._max_response_bytes)
        parser = answer.parser = httptools.HttpResponseParser(answer)
        try:
            await self._read(connection, parser, answer, request, timeouts.get("read"))
        except TimeoutError:
            raise httpx.ReadTimeout("timed out reading the answer", request=request) from None
        response = httpx.Response(
            answer.status, headers=answer.headers, content=b"".join(answer.body),
            request=request,
            extensions={"http_version": b"HTTP/1.1", "reason_phrase": answer.status_phrase})
        return response, answer.done and answer.framed() and answer.keep_alive

    async def _read(self, connection: _Connection, parser: httptools.HttpResponseParser,
                    answer: _Answer, request: httpx.Request, read_s: float | None) -> None:
        """Feed the answer to ``parser`` until it is complete; ``read_s`` bounds each read
        (TimeoutError past it)."""
        received = 0
        loop = asyncio.get_running_loop()
        async with asyncio.timeout(None) as deadline:
            while not answer.done:
                deadline.reschedule(None if read_s is None else loop.time() + read_s)
                try:
                    data = await connection.reader.read(READ_CHUNK)
                except OSError as exc:
                    raise httpx.ReadError(_said(exc), request=request) from exc
                if not data:
                    if answer.head_done and not answer.framed():
                        return  # the close ends a body sent without a length
                    raise httpx.RemoteProtocolError(
                        "the server closed the connection before the answer was complete",
                        request=request)
                received += len(data)
                _feed(parser, data, request)
                if answer.done and answer.status < 200:
                    answer.done = False  # an interim answer: the real one follows
                if not answer.head_done and received > MAX_HEAD_BYTES:
                    raise httpx.RemoteProtocolError(
                        f"the answer's head is longer than {MAX_HEAD_BYTES} bytes",
                        request=request)
                if answer.too_large:
                    raise httpx.RemoteProtocolError(
                        f"the answer is longer than {self._max_response_bytes} bytes",
                        request=request)
                if answer.head_done and not answer.done and (
                        request.method == "HEAD" or answer.status in _NO_BODY_STATUSES):
                    answer.done = True


def _feed(parser: httptools.HttpResponseParser, data: bytes, request: httpx.Request) -> None:
    try:
        parser.feed_data(data)
    except httptools.HttpParserError as exc:
        raise httpx.RemoteProtocolError(f"malformed answer: {exc}", request=request) from exc


def _message(request: httpx.Request, body: bytes) -> bytes:
    """The request's head and body as one write. A streamed body was read whole, so it is
    sent with its length instead of chunked."""
    lines = [b"%s %s HTTP/1.1" % (request.method.encode("ascii"), request.url.raw_path)]
    for name, value in request.headers.raw:
        if name.lower() not in (b"content-length", b"transfer-encoding"):
            lines.append(name + b": " + value)
    if body or request.method not in ("GET", "HEAD"):
        lines.append(b"Content-Length: %d" % len(body))
    return b"\r\n".join(lines) + b"\r\n\r\n" + body


async def _connect(origin: tuple[str, int], request: httpx.Request,
                   timeout_s: float | None) -> _Connection:
    host, port = origin
    try:
        async with asyncio.timeout(timeout_s):
            reader, writer = await asyncio.open_connection(host, port, limit=READ_CHUNK)
    except TimeoutError:
        raise httpx.ConnectTimeout(f"timed out connecting to {host}:{port}",
                                   request=request) from None
    except OSError as exc:
        raise httpx.ConnectError(_said(exc), request=request) from exc
    return _Connection(reader, writer)


def _said(exc: OSError) -> str:
    return str(exc) or type(exc).__name__


def proxied_by_environment() -> bool:
    """Whether the environment names an HTTP(S) proxy, which httpx would route through."""
    proxies = urllib.request.getproxies()
    return any(proxies.get(scheme) for scheme in ("http", "https", "all"))


def open_llm_http() -> httpx.AsyncClient:
    """The process's HTTP client for LLM servers: ``KeepAliveTransport`` under httpx's API,
    or httpx's own when a proxy is configured in the environment."""
    if proxied_by_environment():
        return httpx.AsyncClient()
    return httpx.AsyncClient(transport=KeepAliveTransport())
