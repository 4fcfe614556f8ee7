"""The LLM client's keep-alive transport (app/llm/transport.py) against a raw socket server
that answers each request with scripted bytes: reuse, stale connections, framing, limits,
timeouts and the fallback. The client's own behaviour on it is tested in test_llm_client.py,
which runs every test on both transports."""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field

import httpx
import pytest

from app.llm.transport import KeepAliveTransport, open_llm_http


def ok(body: bytes = b'{"ok":true}', *extra: bytes) -> bytes:
    head = [b"HTTP/1.1 200 OK", b"Content-Type: application/json",
            b"Content-Length: %d" % len(body), *extra]
    return b"\r\n".join(head) + b"\r\n\r\n" + body


Answer = Callable[[int], "bytes | None"]
"""What the server sends for the n-th request overall (0-based); None: close without a word."""


@dataclass
class RawServer:
    answer: Answer
    close_after_answer: bool = False
    delay_s: float = 0.0
    connections: int = 0
    requests: list[bytes] = field(default_factory=list)
    server: asyncio.Server | None = None

    @property
    def url(self) -> str:
        assert self.server is not None
        port = self.server.sockets[0].getsockname()[1]
        return f"http://127.0.0.1:{port}/v1/chat/completions"

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        self.connections += 1
        try:
            while True:
                head = await reader.readuntil(b"\r\n\r\n")
                length = next((int(line.split(b":")[1]) for line in head.split(b"\r\n")
                               if line.lower().startswith(b"content-length:")), 0)
                body = await reader.readexactly(length)
                self.requests.append(head + body)
                answer = self.answer(len(self.requests) - 1)
                if self.delay_s:
                    await asyncio.sleep(self.delay_s)
                if answer is None:
                    break
                writer.write(answer)
                await writer.drain()
                if self.close_after_answer:
                    break
        except (asyncio.IncompleteReadError, ConnectionError):
            pass
        finally:
            writer.close()


@contextlib.asynccontextmanager
async def raw_server(answer: Answer, **options: object) -> AsyncIterator[RawServer]:
    server = RawServer(answer, **options)  # type: ignore[arg-type]
    server.server = await asyncio.start_server(server._serve, "127.0.0.1", 0)
    try:
        yield server
    finally:
        server.server.close()


@pytest.fixture
async def client() -> AsyncIterator[httpx.AsyncClient]:
    async with httpx.AsyncClient(transport=KeepAliveTransport()) as http:
        yield http


async def test_sequential_requests_share_one_connection(client: httpx.AsyncClient) -> None:
    async with raw_server(lambda n: ok(b'{"n":%d}' % n)) as server:
        answers = [await client.post(server.url, json={"q": n}) for n in range(3)]
    assert [a.json() for a in answers] == [{"n": 0}, {"n": 1}, {"n": 2}]
    assert server.connections == 1
    assert answers[0].http_version == "HTTP/1.1"
    assert b'"q": 0' in server.requests[0] or b'"q":0' in server.requests[0]
    assert b"host: 127.0.0.1" in server.requests[0].lower()


async def test_connection_closed_while_pooled_is_replaced(client: httpx.AsyncClient) -> None:
    # The server closes each connection after its answer: the pooled one is dead by the next
    # request, which goes out once more on a new connection.
    async with raw_server(lambda n: ok(), close_after_answer=True) as server:
        first = await client.post(server.url, json={})
        await asyncio.sleep(0.05)  # the close reaches the pooled connection
        second = await client.post(server.url, json={})
    assert (first.status_code, second.status_code) == (200, 200)
    assert server.connections == 2


async def test_a_pooled_connection_closed_after_the_request_is_an_error_not_a_resend(
        client: httpx.AsyncClient) -> None:
    # The server read the second request and closed without a word: it may have acted on it,
    # so it is not sent again here (the LLM client decides, as under httpcore).
    async with raw_server(lambda n: None if n == 1 else ok()) as server:
        await client.post(server.url, json={})
        with pytest.raises(httpx.RemoteProtocolError, match="before the answer"):
            await client.post(server.url, json={})
        after = await client.post(server.url, json={})
    assert after.status_code == 200
    assert len(server.requests) == 3 and server.connections == 2


async def test_fresh_connection_closed_without_answer_is_an_error(
        client: httpx.AsyncClient) -> None:
    async with raw_server(lambda n: None) as server:
        with pytest.raises(httpx.RemoteProtocolError, match="before the answer"):
            await client.post(server.url, json={})
    assert len(server.requests) == 1  # not sent twice


async def test_close_mid_body_is_an_error_and_not_retried(client: httpx.AsyncClient) -> None:
    cut = ok(b'{"long": "' + b"x" * 100 + b'"}')[:-20]
    async with raw_server(lambda n: cut, close_after_answer=True) as server:
        with pytest.raises(httpx.RemoteProtocolError):
            await client.post(server.url, json={})
    assert len(server.requests) == 1


async def test_chunked_answer_is_joined(client: httpx.AsyncClient) -> None:
    chunked = (b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n"
               b"5\r\n{\"a\":\r\n3\r\n 1}\r\n0\r\n\r\n")
    async with raw_server(lambda n: chunked) as server:
        first = await client.post(server.url, json={})
        second = await client.post(server.url, json={})
    assert first.json() == {"a": 1} and second.json() == {"a": 1}
    assert server.connections == 1


async def test_body_ended_by_close_is_read_whole_and_not_pooled(
        client: httpx.AsyncClient) -> None:
    unframed = b'HTTP/1.1 200 OK\r\nConnection: close\r\n\r\n{"until": "close"}'
    async with raw_server(lambda n: unframed, close_after_answer=True) as server:
        first = await client.post(server.url, json={})
        second = await client.post(server.url, json={})
    assert first.json() == second.json() == {"until": "close"}
    assert server.connections == 2


async def test_connection_close_header_is_honoured(client: httpx.AsyncClient) -> None:
    async with raw_server(lambda n: ok(b"{}", b"Connection: close")) as server:
        await client.post(server.url, json={})
        await client.post(server.url, json={})
    assert server.connections == 2


async def test_interim_answer_is_skipped(client: httpx.AsyncClient) -> None:
    async with raw_server(lambda n: b"HTTP/1.1 100 Continue\r\n\r\n" + ok(b'{"final":1}')
                          ) as server:
        answer = await client.post(server.url, json={})
    assert (answer.status_code, answer.json()) == (200, {"final": 1})


async def test_error_status_and_headers_come_through(client: httpx.AsyncClient) -> None:
    busy = (b"HTTP/1.1 429 Too Many Requests\r\nRetry-After: 3\r\nContent-Length: 4\r\n\r\n"
            b"slow")
    async with raw_server(lambda n: busy) as server:
        answer = await client.post(server.url, json={})
    assert (answer.status_code, answer.headers["retry-after"], answer.text) == (429, "3", "slow")
    assert answer.reason_phrase == "Too Many Requests"


async def test_gzip_answer_is_decoded(client: httpx.AsyncClient) -> None:
    import gzip
    packed = gzip.compress(b'{"packed": true}')
    async with raw_server(lambda n: ok(packed, b"Content-Encoding: gzip")) as server:
        answer = await client.post(server.url, json={})
    assert answer.json() == {"packed": True}


async def test_answer_longer_than_the_bound_is_refused() -> None:
    async with (httpx.AsyncClient(transport=KeepAliveTransport(max_response_bytes=1000))
                as http, raw_server(lambda n: ok(b"x" * 5000)) as server):
        with pytest.raises(httpx.RemoteProtocolError, match="longer than 1000 bytes"):
            await http.post(server.url, json={})


async def test_endless_head_is_refused(client: httpx.AsyncClient) -> None:
    endless = b"HTTP/1.1 200 OK\r\n" + b"X-Pad: " + b"y" * 100_000 + b"\r\n"
    async with raw_server(lambda n: endless) as server:
        with pytest.raises(httpx.RemoteProtocolError, match="head is longer"):
            await client.post(server.url, json={})


async def test_garbage_answer_is_a_protocol_error(client: httpx.AsyncClient) -> None:
    async with raw_server(lambda n: b"SMTP ready\r\n\r\n") as server:
        with pytest.raises(httpx.RemoteProtocolError, match="malformed"):
            await client.post(server.url, json={})


async def test_read_timeout(client: httpx.AsyncClient) -> None:
    async with raw_server(lambda n: ok(), delay_s=2.0) as server:
        with pytest.raises(httpx.ReadTimeout):
            await client.post(server.url, json={}, timeout=0.2)


async def test_refused_connection_is_a_connect_error(client: httpx.AsyncClient) -> None:
    async with raw_server(lambda n: ok()) as server:
        url = server.url
    with pytest.raises(httpx.ConnectError):
        await client.post(url, json={})


async def test_cancelled_request_does_not_pool_its_connection(
        client: httpx.AsyncClient) -> None:
    async with raw_server(lambda n: ok(), delay_s=0.3) as server:
        with pytest.raises(TimeoutError):
            async with asyncio.timeout(0.1):
                await client.post(server.url, json={})
        server.delay_s = 0.0
        answer = await client.post(server.url, json={})
    # The cancelled request's late answer must not be read as the next request's.
    assert answer.status_code == 200
    assert server.connections == 2


async def test_trace_hears_the_request_sent(client: httpx.AsyncClient) -> None:
    events: list[str] = []

    async def trace(event: str, info: dict[str, object]) -> None:
        events.append(event)

    async with raw_server(lambda n: ok()) as server:
        await client.post(server.url, json={}, extensions={"trace": trace})
    assert events == ["http11.send_request_body.complete"]


async def test_https_goes_to_the_fallback() -> None:
    seen: list[str] = []

    def handler(request: httpx.Request) -> httpx.Response:
        seen.append(str(request.url))
        return httpx.Response(200, json={"via": "fallback"})

    transport = KeepAliveTransport(fallback=httpx.MockTransport(handler))
    async with httpx.AsyncClient(transport=transport) as http:
        answer = await http.post("https://llm.example/v1/chat/completions", json={})
    assert answer.json() == {"via": "fallback"}
    assert seen == ["https://llm.example/v1/chat/completions"]


async def test_a_proxy_in_the_environment_keeps_httpx_own_transport(
        monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY", "http_proxy", "https_proxy",
                 "all_proxy"):
        monkeypatch.delenv(name, raising=False)
    async with open_llm_http() as direct:
        assert isinstance(direct._transport, KeepAliveTransport)
    monkeypatch.setenv("HTTPS_PROXY", "http://proxy.internal:3128")
    async with open_llm_http() as proxied:
        assert not isinstance(proxied._transport, KeepAliveTransport)
