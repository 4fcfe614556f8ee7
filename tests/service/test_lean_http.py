"""perf/lean_http.py, the load generator's HTTP/1.1 client, against a real loopback server
that answers each request with the next scripted raw response."""

from __future__ import annotations

import asyncio
import importlib.util
import json
import socket
import sys
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _load_module() -> ModuleType:
    spec = importlib.util.spec_from_file_location("lean_http", ROOT / "perf" / "lean_http.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("lean_http", module)
    spec.loader.exec_module(module)
    return module


lean = _load_module()


@dataclass
class Scripted:
    port: int
    responses: list[bytes]
    requests: list[bytes] = field(default_factory=list)
    connections: int = 0


@pytest.fixture
async def server() -> AsyncIterator[Scripted]:
    script = Scripted(0, [])

    async def handle(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        script.connections += 1
        try:
            while True:
                head = await reader.readuntil(b"\r\n\r\n")
                length = 0
                for line in head.split(b"\r\n"):
                    if line.lower().startswith(b"content-length:"):
                        length = int(line.split(b":")[1])
                script.requests.append(head + await reader.readexactly(length))
                if not script.responses:  # nothing scripted: hold the line until the client goes
                    await reader.read()
                    break
                answer = script.responses.pop(0)
                writer.write(answer)
                await writer.drain()
                if b"Connection: close" in answer:
                    break
        except (asyncio.IncompleteReadError, ConnectionError):
            pass
        writer.close()

    listener = await asyncio.start_server(handle, "127.0.0.1", 0)
    script.port = listener.sockets[0].getsockname()[1]
    async with listener:
        yield script


def _response(status: str, body: bytes = b"", *headers: str) -> bytes:
    lines = [f"HTTP/1.1 {status}", *headers]
    return ("\r\n".join(lines) + "\r\n\r\n").encode() + body


async def test_keep_alive_json_round_trip_on_one_connection(server: Scripted) -> None:
    body = json.dumps({"status": "succeeded"}).encode()
    server.responses += [_response("200 OK", body, f"Content-Length: {len(body)}", "ETag: \"v1\""),
                         _response("304 Not Modified", b"", "ETag: \"v1\"")]
    connection = lean.Connection("127.0.0.1", server.port)
    first = await connection.request("POST", "/v1/plans", json_body={"task": "stack"})
    second = await connection.request("GET", "/v1/jobs/x", headers={"If-None-Match": "\"v1\""})
    await connection.close()
    assert first.status_code == 200 and first.json() == {"status": "succeeded"}
    assert first.headers["etag"] == "\"v1\""  # names in lower case
    assert second.status_code == 304 and second.content == b""
    assert server.connections == 1
    sent = server.requests[0]
    assert sent.startswith(b"POST /v1/plans HTTP/1.1\r\n")
    assert b"Content-Type: application/json" in sent and sent.endswith(b'{"task": "stack"}')
    assert b"If-None-Match: \"v1\"" in server.requests[1]


async def test_chunked_body_with_trailer(server: Scripted) -> None:
    server.responses.append(_response(
        "200 OK", b"4\r\nWiki\r\n6;ext=1\r\npedia \r\n0\r\nX-Trailer: y\r\n\r\n",
        "Transfer-Encoding: chunked"))
    connection = lean.Connection("127.0.0.1", server.port)
    reply = await connection.request("GET", "/")
    await connection.close()
    assert reply.text == "Wikipedia "


async def test_connection_close_and_a_read_to_the_end_reconnect(server: Scripted) -> None:
    server.responses += [_response("200 OK", b"ab", "Content-Length: 2", "Connection: close"),
                         _response("500 Internal Server Error", b"boom", "Connection: close"),
                         _response("200 OK", b"c", "Content-Length: 1")]
    connection = lean.Connection("127.0.0.1", server.port)
    replies = [await connection.request("GET", "/") for _ in range(3)]
    await connection.close()
    assert [(r.status_code, r.content) for r in replies] == [(200, b"ab"), (500, b"boom"),
                                                            (200, b"c")]
    assert server.connections == 3


async def test_malformed_or_cut_responses_are_transport_errors(server: Scripted) -> None:
    server.responses += [b"SPDY/3 200 OK\r\n\r\n",
                         _response("200 OK", b"short", "Content-Length: 50", "Connection: close"),
                         _response("200 OK", b"ok", "Content-Length: 2")]
    connection = lean.Connection("127.0.0.1", server.port)
    with pytest.raises(lean.TransportError, match=r"not an HTTP/1\.x response"):
        await connection.request("GET", "/")
    with pytest.raises(lean.TransportError, match="IncompleteReadError"):
        await connection.request("GET", "/")
    # After each error the next request opens a fresh connection.
    assert (await connection.request("GET", "/")).content == b"ok"
    await connection.close()


async def test_refused_and_timed_out_requests_are_transport_errors(server: Scripted) -> None:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        free_port = probe.getsockname()[1]
    with pytest.raises(lean.TransportError, match=r"ConnectionRefused|OSError"):
        await lean.Connection("127.0.0.1", free_port).request("GET", "/")
    # The scripted server has nothing to answer: the request waits for its timeout.
    slow = lean.Connection("127.0.0.1", server.port, timeout_s=0.2)
    with pytest.raises(lean.TransportError, match="TimeoutError"):
        await slow.request("GET", "/")
    await slow.close()
