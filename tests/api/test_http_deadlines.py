"""Deadlines at the HTTP edge, against a real ``duplex serve`` on loopback with short ones: a
client that drip-feeds (or stalls in) its request's head or body is answered 408 and closed
within its deadline, an idle kept-alive connection is closed after the keep-alive timeout, a
connection past ``DUPLEX_LIMIT_CONCURRENCY`` gets 503, and other clients are served meanwhile.
"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from urllib.parse import urlsplit

import httpx
import pytest
from conftest import Server, start_server

HEAD_S = 1.5
BODY_S = 1.5
KEEP_ALIVE_S = 1
LIMIT = 12
MARGIN_S = 2.0
"""What a loaded two-core machine may add to a deadline before the close is seen."""
BODY_GRACE_S = 1.0
"""app.api.deadlines.BODY_GRACE_S: the connection's own body deadline comes this much later."""
GIVE_UP_S = 12.0
"""A dripper stops here: a server without deadlines would hold it for as long as it drips."""
DRIP_S = 0.25

pytestmark = pytest.mark.timeout(120)


@dataclass(frozen=True)
class Ended:
    seconds: float
    """From the first byte sent (or the connection, for one that sends nothing) to the close."""
    closed: bool
    """False: still open at GIVE_UP_S."""
    data: bytes


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    tmp = tmp_path_factory.mktemp("deadlines")
    served = start_server(tmp, database_url=f"sqlite+aiosqlite:///{tmp / 'duplex.db'}", env={
        "DUPLEX_REQUEST_HEAD_TIMEOUT_S": str(HEAD_S),
        "DUPLEX_REQUEST_BODY_TIMEOUT_S": str(BODY_S),
        "DUPLEX_KEEP_ALIVE_TIMEOUT_S": str(KEEP_ALIVE_S),
        "DUPLEX_LIMIT_CONCURRENCY": str(LIMIT),
    })
    try:
        yield served
    finally:
        served.stop()


def _connect(server: Server) -> socket.socket:
    address = urlsplit(server.url)
    sock = socket.create_connection((address.hostname, address.port), timeout=10)
    sock.settimeout(DRIP_S)
    return sock


def _until_closed(sock: socket.socket, started: float, drip: bytes = b"") -> Ended:
    """Read until the server closes; meanwhile send ``drip`` a byte every DRIP_S."""
    data, position = b"", 0
    with sock:
        while time.monotonic() - started < GIVE_UP_S:
            try:
                chunk = sock.recv(65536)
            except TimeoutError:
                if position < len(drip):
                    try:
                        sock.sendall(drip[position:position + 1])
                    except OSError:  # closed while dripping (a reset): closed all the same
                        return Ended(time.monotonic() - started, True, data)
                    position += 1
                continue
            except ConnectionResetError:
                return Ended(time.monotonic() - started, True, data)
            if not chunk:
                return Ended(time.monotonic() - started, True, data)
            data += chunk
    return Ended(time.monotonic() - started, False, data)


def _send_then_watch(server: Server, prefix: bytes, drip: bytes = b"") -> Ended:
    sock = _connect(server)
    started = time.monotonic()
    sock.sendall(prefix)
    return _until_closed(sock, started, drip)


def _problem_408(data: bytes) -> dict[str, object]:
    head, _, body = data.partition(b"\r\n\r\n")
    assert head.startswith(b"HTTP/1.1 408 "), data
    assert b"content-type: application/problem+json" in head.lower(), head
    problem: dict[str, object] = json.loads(body)
    assert problem["status"] == 408 and problem["code"] == "request_timeout", problem
    return problem


HEAD = b"GET /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\n"
PLAN_HEAD = (b"POST /v1/plans HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
             b"Content-Length: 100000\r\n\r\n")


def test_a_stalled_head_gets_408_problem_and_a_close(server: Server) -> None:
    ended = _send_then_watch(server, HEAD + b"X-Half: ")
    assert ended.closed and ended.seconds < HEAD_S + MARGIN_S, ended
    assert "headers" in str(_problem_408(ended.data)["detail"])


def test_a_stalled_body_gets_408_problem_and_a_close(server: Server) -> None:
    ended = _send_then_watch(server, PLAN_HEAD + b'{"task": "')
    assert ended.closed and ended.seconds < BODY_S + MARGIN_S, ended
    assert "body" in str(_problem_408(ended.data)["detail"])


def test_a_connection_that_sends_nothing_is_closed(server: Server) -> None:
    sock = _connect(server)
    ended = _until_closed(sock, time.monotonic())
    assert ended.closed and ended.seconds < HEAD_S + MARGIN_S and ended.data == b"", ended


def test_drippers_are_closed_in_time_while_others_are_served(server: Server) -> None:
    # Mid-header and mid-body drippers, a byte every 0.25 s (each byte would reset uvicorn's
    # keep-alive timer), and a body no route reads (GET /healthz answers without it).
    jobs = {
        "head": (HEAD, b"X-Slow: " + b"a" * 200, HEAD_S),
        "body": (PLAN_HEAD + b"{", b'"task": "' + b"a" * 200, BODY_S),
        "unread body": (b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 1000\r\n\r\n",
                        b"a" * 200, BODY_S + BODY_GRACE_S),
    }
    results: dict[str, Ended] = {}

    def run(name: str) -> None:
        prefix, drip, _ = jobs[name]
        results[name] = _send_then_watch(server, prefix, drip)

    threads = [threading.Thread(target=run, args=(name,)) for name in jobs for _ in range(2)]
    for thread in threads:
        thread.start()
    time.sleep(0.5)
    with server.client() as client:  # served meanwhile, on connections of its own
        for _ in range(3):
            started = time.monotonic()
            assert client.get("/v1/jobs").status_code == 200
            assert time.monotonic() - started < 2.0
            time.sleep(0.3)
    for thread in threads:
        thread.join()
    for name, (_, _, deadline_s) in jobs.items():
        ended = results[name]
        assert ended.closed and ended.seconds < deadline_s + MARGIN_S, (name, ended)
    if results["head"].data:  # unless the close outran the answer (a reset)
        _problem_408(results["head"].data)
    assert results["unread body"].data.startswith(b"HTTP/1.1 200 "), results["unread body"]


def test_an_idle_kept_alive_connection_is_closed(server: Server) -> None:
    sock = _connect(server)
    started = time.monotonic()
    sock.sendall(b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
    ended = _until_closed(sock, started)
    assert ended.data.startswith(b"HTTP/1.1 200 "), ended
    assert ended.closed and ended.seconds < KEEP_ALIVE_S + MARGIN_S, ended


def test_connections_past_the_limit_get_503(server: Server) -> None:
    held = [_connect(server) for _ in range(LIMIT)]
    try:
        time.sleep(0.2)  # accepted by the server
        response = httpx.get(server.url + "/healthz", timeout=10)
        assert response.status_code == 503, response.text
    finally:
        for sock in held:
            sock.close()
    time.sleep(0.3)
    assert httpx.get(server.url + "/healthz", timeout=10).status_code == 200


def test_the_settings_default_to_bounded_values() -> None:
    from app.config import Settings

    defaults = {name: field.default for name, field in Settings.model_fields.items()}
    assert defaults["keep_alive_timeout_s"] == 5 and defaults["limit_concurrency"] == 500
    assert defaults["request_head_timeout_s"] == 10 and defaults["request_body_timeout_s"] == 30
