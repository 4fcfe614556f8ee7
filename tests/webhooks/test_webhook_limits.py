"""A webhook receiver cannot hold a delivery try open or fill the service's memory (issue 16
item 4): a try reads the status and at most a few KB of the answer, within one total deadline.

One real ``duplex serve`` (the rule extractor: the job ends on the fast path and its webhook
goes at once) that allows private addresses (``DUPLEX_WEBHOOK_ALLOW_PRIVATE=1``, the receivers
listen on 127.0.0.1) and gives each try 1.5 s. The receivers are real TCP servers that write
their answers by hand: a 256 MB body as fast as the socket takes it, a body dripped a byte at a
time, a status line and headers dripped the same way.
"""

from __future__ import annotations

import contextlib
import socket
import socketserver
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from conftest import Server
from support.api import P02_TASK, launch, wait_up
from support.slow import db_rows, wait_for

DEADLINE_S = 1.5
HUGE_BYTES = 256 * 1024 * 1024
DRIP_EVERY_S = 0.05
# A loaded machine (two cores, other suites) may add this much to a deadline.
SLACK_S = 6.0
# The most the server's peak memory may grow by while a huge answer is refused; reading it
# whole grows it by the answer's size at least.
MEMORY_GROWTH_MB = 48


class Receiver:
    """A TCP server on 127.0.0.1: reads each HTTP request whole, then lets ``answer`` write the
    reply on the raw socket. Counts what it wrote before the client hung up."""

    def __init__(self, answer: Callable[[socket.socket], None]) -> None:
        self.requests = 0
        self.sent = 0
        receiver = self

        class Handler(socketserver.BaseRequestHandler):
            def handle(self) -> None:
                connection: socket.socket = self.request
                data = b""
                while b"\r\n\r\n" not in data:
                    chunk = connection.recv(65536)
                    if not chunk:
                        return
                    data += chunk
                head, _, body = data.partition(b"\r\n\r\n")
                length = next((int(line.split(b":", 1)[1]) for line in head.split(b"\r\n")
                               if line.lower().startswith(b"content-length:")), 0)
                while len(body) < length:
                    body += connection.recv(65536)
                receiver.requests += 1
                # OSError: the client hung up, which is what a refused answer looks like here.
                with contextlib.suppress(OSError):
                    answer(connection)

        self.server = socketserver.ThreadingTCPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    def send(self, connection: socket.socket, data: bytes) -> None:
        connection.sendall(data)
        self.sent += len(data)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server.server_address[1]}/hook"

    def __enter__(self) -> Receiver:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.server.shutdown()
        self.server.server_close()


@dataclass(frozen=True)
class Service:
    server: Server
    database: Path


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Service]:
    tmp = tmp_path_factory.mktemp("webhook-limits")
    database = tmp / "duplex.db"
    server = wait_up(launch(tmp, f"sqlite+aiosqlite:///{database}", {
        "DUPLEX_WEBHOOK_ALLOW_PRIVATE": "1", "DUPLEX_WEBHOOK_TIMEOUT_S": str(DEADLINE_S)}))
    try:
        yield Service(server, database)
    finally:
        server.stop()


def _plan(service: Service, webhook_url: str) -> str:
    with service.server.client() as client:
        response = client.post("/v1/plans", json={
            "domain": "blocksworld", "task": P02_TASK, "options": {"webhook_url": webhook_url}})
    assert response.status_code == 200, response.text
    job_id: str = response.json()["id"]
    return job_id


def _deliveries(service: Service, job_id: str, count: int, seconds: float
                ) -> list[tuple[Any, ...]]:
    sql = ("SELECT attempt_no, status_code, error FROM webhook_deliveries WHERE job_id = ? "
           "ORDER BY attempt_no")
    rows: list[tuple[Any, ...]] = wait_for(
        lambda: (found := db_rows(service.database, sql, job_id)) and len(found) >= count
        and found, seconds, f"fewer than {count} deliveries recorded within {seconds} s")
    return rows


def _peak_rss_mb(pid: int) -> float:
    """The process's peak resident memory so far (VmHWM), in MB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise AssertionError("no VmHWM in /proc status")


def test_a_huge_answer_is_not_read(service: Service) -> None:
    def huge(connection: socket.socket) -> None:
        receiver.send(connection, f"HTTP/1.1 200 OK\r\nContent-Length: {HUGE_BYTES}\r\n"
                                  "Content-Type: application/octet-stream\r\n\r\n".encode())
        block = b"x" * (1024 * 1024)
        for _ in range(HUGE_BYTES // len(block)):
            receiver.send(connection, block)

    pid = service.server.process.pid
    before = _peak_rss_mb(pid)
    with Receiver(huge) as receiver:
        started = time.monotonic()
        job_id = _plan(service, receiver.url)
        ((attempt_no, status, error),) = _deliveries(service, job_id, 1, DEADLINE_S + SLACK_S)
        elapsed = time.monotonic() - started
    grown = _peak_rss_mb(pid) - before
    # The receiver answered 200, and that is what counts; its body was left unread.
    assert (attempt_no, status, error) == (1, 200, None)
    assert grown < MEMORY_GROWTH_MB, f"peak memory grew {grown:.0f} MB"
    assert receiver.sent < HUGE_BYTES // 8, f"{receiver.sent} bytes were taken"
    assert elapsed < DEADLINE_S + SLACK_S


@pytest.mark.parametrize("part", ["body", "head"])
def test_a_dripping_answer_is_a_timed_out_try(service: Service, part: str) -> None:
    def drip(connection: socket.socket) -> None:
        if part == "body":
            receiver.send(connection, b"HTTP/1.1 200 OK\r\nContent-Length: 100000\r\n\r\n")
            dripped = b"x" * 100_000
        else:  # the status line and then headers without end
            dripped = b"HTTP/1.1 200 OK\r\n" + b"X-Pad: y\r\n" * 10_000
        for byte in dripped:
            receiver.send(connection, bytes([byte]))
            time.sleep(DRIP_EVERY_S)

    with Receiver(drip) as receiver:
        started = time.monotonic()
        job_id = _plan(service, receiver.url)
        _deliveries(service, job_id, 1, DEADLINE_S + SLACK_S)
        first_s = time.monotonic() - started
        # A retry follows (after 0.5 s) and gets a deadline of its own.
        rows = _deliveries(service, job_id, 2, 2 * DEADLINE_S + 0.5 + SLACK_S)
    assert first_s < DEADLINE_S + SLACK_S
    stalled = "(status 200 came, then the answer stalled)"
    for attempt_no, status, error in rows[:2]:
        assert status is None, rows
        assert error.startswith(f"timeout: the try took longer than its {DEADLINE_S:g} s"), error
        assert (stalled in error) is (part == "body"), error
        assert attempt_no in (1, 2)
    assert receiver.requests >= 2
