"""A lean HTTP/1.1 client for the load generator's timed requests.

The load test measures the service's own overhead as the client sees it, so whatever the
client spends on a request is counted against the service. httpx spends about 0.8 ms of its
own on a loopback request here, and about 2.5 ms after the connection sat idle for the length
of an LLM call (perf/RESULTS.md): more than some of the service's parts. Load generators
(wrk, ab, h2load) are lean for that reason. This one speaks just what the service answers: one
request at a time per keep-alive connection, bodies by Content-Length or chunked, reconnecting
after an error or a ``Connection: close``. ``HttpxConnection`` offers the same interface on
httpx, for comparing the two (``load.py --http-client httpx``).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
from dataclasses import dataclass, field
from typing import Any, Protocol

import httpx

NO_BODY_STATUSES = frozenset({204, 304})
MAX_HEAD_BYTES = 64 * 1024


class TransportError(Exception):
    """The request got no complete response: refused, reset, timed out, or malformed."""


@dataclass(frozen=True)
class Reply:
    status_code: int
    headers: dict[str, str] = field(default_factory=dict)
    """Header names in lower case; a repeated header keeps its last value."""
    content: bytes = b""

    def json(self) -> Any:
        return json.loads(self.content)

    @property
    def text(self) -> str:
        return self.content.decode("utf-8", errors="replace")


class Requester(Protocol):
    async def request(self, method: str, path: str, *, json_body: Any = None,
                      headers: dict[str, str] | None = None) -> Reply: ...

    async def close(self) -> None: ...


def _head(method: str, path: str, host: str, headers: dict[str, str], length: int | None) -> bytes:
    lines = [f"{method} {path} HTTP/1.1", f"Host: {host}"]
    lines += [f"{name}: {value}" for name, value in headers.items()]
    if length is not None:
        lines += ["Content-Type: application/json", f"Content-Length: {length}"]
    return ("\r\n".join(lines) + "\r\n\r\n").encode("latin-1")


def _parse_head(data: bytes) -> tuple[int, dict[str, str]]:
    status_line, *header_lines = data.decode("latin-1").split("\r\n")
    version, _, rest = status_line.partition(" ")
    if not version.startswith("HTTP/1."):
        raise TransportError(f"not an HTTP/1.x response: {status_line[:80]!r}")
    status = int(rest.partition(" ")[0])
    headers = {}
    for line in header_lines:
        if line:
            name, _, value = line.partition(":")
            headers[name.strip().lower()] = value.strip()
    return status, headers


class Connection:
    """One keep-alive connection to ``host:port``, opened on first use and again after an
    error or a ``Connection: close``. One request at a time: give each client task its own."""

    def __init__(self, host: str, port: int, *, timeout_s: float = 120.0) -> None:
        self._host, self._port, self._timeout_s = host, port, timeout_s
        self._streams: tuple[asyncio.StreamReader, asyncio.StreamWriter] | None = None

    async def request(self, method: str, path: str, *, json_body: Any = None,
                      headers: dict[str, str] | None = None) -> Reply:
        body = None if json_body is None else json.dumps(json_body).encode()
        head = _head(method, path, f"{self._host}:{self._port}", headers or {},
                     None if body is None else len(body))
        try:
            async with asyncio.timeout(self._timeout_s):
                reader, writer = await self._open()
                writer.write(head + body if body is not None else head)
                await writer.drain()
                status, response_headers = _parse_head(
                    (await reader.readuntil(b"\r\n\r\n"))[:-4])
                content = await self._read_body(reader, status, response_headers)
        except (OSError, EOFError, TimeoutError, ValueError, TransportError,
                asyncio.LimitOverrunError) as exc:
            await self.close()
            if isinstance(exc, TransportError):
                raise
            raise TransportError(f"{type(exc).__name__}: {exc}") from exc
        if response_headers.get("connection", "").lower() == "close":
            await self.close()
        return Reply(status, response_headers, content)

    async def _open(self) -> tuple[asyncio.StreamReader, asyncio.StreamWriter]:
        if self._streams is None:
            self._streams = await asyncio.open_connection(self._host, self._port,
                                                          limit=MAX_HEAD_BYTES)
        return self._streams

    async def _read_body(self, reader: asyncio.StreamReader, status: int,
                         headers: dict[str, str]) -> bytes:
        if status in NO_BODY_STATUSES or 100 <= status < 200:
            return b""
        if "chunked" in headers.get("transfer-encoding", "").lower():
            chunks: list[bytes] = []
            while True:
                size = int((await reader.readuntil(b"\r\n")).split(b";")[0], 16)
                if size == 0:
                    while await reader.readuntil(b"\r\n") != b"\r\n":  # trailers
                        pass
                    return b"".join(chunks)
                chunks.append((await reader.readexactly(size + 2))[:-2])
        if "content-length" in headers:
            return await reader.readexactly(int(headers["content-length"]))
        # Neither: the body runs to the end of the connection.
        content = await reader.read()
        await self.close()
        return content

    async def close(self) -> None:
        if self._streams is not None:
            _, writer = self._streams
            self._streams = None
            writer.close()
            with contextlib.suppress(OSError):
                await writer.wait_closed()


class HttpxConnection:
    """The same interface on a shared httpx client."""

    def __init__(self, client: httpx.AsyncClient) -> None:
        self._client = client

    async def request(self, method: str, path: str, *, json_body: Any = None,
                      headers: dict[str, str] | None = None) -> Reply:
        try:
            response = await self._client.request(method, path, json=json_body, headers=headers)
        except httpx.HTTPError as exc:
            raise TransportError(f"{type(exc).__name__}: {exc}") from exc
        return Reply(response.status_code, {k.lower(): v for k, v in response.headers.items()},
                     response.content)

    async def close(self) -> None:
        pass  # the shared client is closed by its owner
