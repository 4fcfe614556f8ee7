"""A webhook receiver on loopback for the tests that follow a job's webhooks (no tests here)."""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any


@dataclass
class Hooks:
    """The bodies the receiver got, in order."""

    url: str
    bodies: list[dict[str, Any]] = field(default_factory=list)
    arrived: threading.Condition = field(default_factory=threading.Condition)

    def wait_for(self, event: str, job_id: str, timeout_s: float = 60.0, **fields: Any
                 ) -> dict[str, Any]:
        """The first body of ``event`` for the job with these ``fields``, once it came."""
        def found() -> dict[str, Any] | None:
            return next((b for b in self.bodies if b["event"] == event and b["job_id"] == job_id
                         and all(b.get(k) == v for k, v in fields.items())), None)
        with self.arrived:
            assert self.arrived.wait_for(lambda: found() is not None, timeout_s), self.bodies
            body = found()
        assert body is not None
        return body


@contextmanager
def webhook_receiver() -> Iterator[Hooks]:
    """A receiver answering 204 to every POST, for as long as the block runs."""
    receiver: Hooks

    class Handler(BaseHTTPRequestHandler):
        def do_POST(self) -> None:
            body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
            self.send_response(204)
            self.end_headers()
            with receiver.arrived:
                receiver.bodies.append(body)
                receiver.arrived.notify_all()

        def log_message(self, format: str, *args: Any) -> None:
            pass

    http = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    receiver = Hooks(f"http://127.0.0.1:{http.server_address[1]}/hook")
    thread = threading.Thread(target=http.serve_forever, daemon=True)
    thread.start()
    try:
        yield receiver
    finally:
        http.shutdown()
        http.server_close()
