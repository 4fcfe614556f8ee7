"""A scripted OpenAI-compatible chat-completions server, over real HTTP on 127.0.0.1.

The only fake the test suite allows sits here, at the LLM edge. It answers
``POST /v1/chat/completions`` from a script and records every request:

    with FakeLLM() as fake:                      # or the ``fake_llm`` pytest fixture
        fake.queue(Reply.json({"objects": []}), Reply.error(503, retry_after="1"))
        fake.when("stack", Reply.text("```json\\n{}\\n```"))  # last user message contains it
        fake.set_default(lambda request: {"echo": request["model"]})  # computed from the request
        ... LLMConfig(base_url=fake.url, ...) ...
        fake.requests[0].body["response_format"]

An answer is a ``Reply``, a dict or list (sent as JSON content), a str (sent as text content), or a
callable that receives the request JSON and returns one of those. Rules (``when``) are tried first,
then the queue in order, then the default; with none of them the server answers 500 so a missing
script shows up as a failure, not a hang.

As a process, for load tests: ``python tests/fakes/fake_llm.py --port 8901 --script script.json`` (port 0
picks a free one; the first stdout line is ``listening on <url>``). The script file holds
``{"queue": [answer...], "rules": [{"match": "text", "answer": answer, "times": 1}],
"default": answer, "reject_json_schema": false, "reject_json_object": false}``, each answer one of
``{"json": ...}``, ``{"text": "..."}``, ``{"error": 503, "body": "...", "retry_after": "1"}``,
``{"drop": true}``, ``{"truncated": ...}``, ``{"malformed": true}``, ``{"copy_example": true}``
(the worked example's answer, copied from the prompt, as small models copy a few-shot example:
``copy_worked_example``), any with ``"delay_s"`` and
``"usage": [prompt, completion]``. ``GET /_fake/stats`` answers ``{"served": N}``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import signal
import socket
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from types import TracebackType
from typing import Any, Literal, cast

import pytest

ReplyKind = Literal["content", "error", "drop"]


@dataclass(frozen=True)
class Reply:
    """One scripted answer."""

    kind: ReplyKind = "content"
    content: str | None = ""
    """Message content sent back (kind "content"); None sends ``"content": null``."""
    status: int = 200
    body: str = ""
    """Response body of an error (kind "error")."""
    retry_after: str | None = None
    delay_s: float = 0.0
    """Wait this long before answering (or dropping)."""
    finish_reason: str = "stop"
    usage: tuple[int, int] | None = None
    """(prompt_tokens, completion_tokens) to report; None reports an estimate."""

    @classmethod
    def json(cls, value: Any, *, delay_s: float = 0.0) -> Reply:
        return cls(content=json.dumps(value), delay_s=delay_s)

    @classmethod
    def text(cls, content: str | None, *, delay_s: float = 0.0) -> Reply:
        return cls(content=content, delay_s=delay_s)

    @classmethod
    def error(
        cls,
        status: int,
        body: str | Mapping[str, Any] = "",
        *,
        retry_after: str | float | None = None,
        delay_s: float = 0.0,
    ) -> Reply:
        text = body if isinstance(body, str) else json.dumps(body)
        after = None if retry_after is None else str(retry_after)
        return cls(kind="error", status=status, body=text, retry_after=after, delay_s=delay_s)

    @classmethod
    def dropped(cls, *, delay_s: float = 0.0) -> Reply:
        """Close the connection without answering."""
        return cls(kind="drop", delay_s=delay_s)

    @classmethod
    def truncated(cls, value: Any, *, keep: float = 0.6) -> Reply:
        """The JSON of ``value`` cut off part-way, as when a model hits max_tokens."""
        text = json.dumps(value)
        return cls(content=text[: max(1, int(len(text) * keep))], finish_reason="length")

    @classmethod
    def malformed(cls) -> Reply:
        return cls(content='{"objects": [{"name": "b1", "type": }], "init": [}')

    def with_usage(self, prompt_tokens: int, completion_tokens: int) -> Reply:
        return dataclasses.replace(self, usage=(prompt_tokens, completion_tokens))

    def with_delay(self, delay_s: float) -> Reply:
        return dataclasses.replace(self, delay_s=delay_s)


AnswerValue = Reply | dict[str, Any] | list[Any] | str
Answer = AnswerValue | Callable[[dict[str, Any]], AnswerValue]
Matcher = str | Callable[[dict[str, Any]], bool]


@dataclass(frozen=True)
class RecordedRequest:
    method: str
    path: str
    headers: dict[str, str]
    """Header names lower-cased."""
    body: dict[str, Any] | None
    """The request JSON; None when the body was not a JSON object."""

    @property
    def response_format(self) -> str | None:
        """The requested response_format type, or None for plain text."""
        fmt = (self.body or {}).get("response_format")
        return fmt.get("type") if isinstance(fmt, dict) else None

    @property
    def last_user_message(self) -> str:
        return _last_user_message(self.body or {})


@dataclass
class _Rule:
    matcher: Matcher
    answer: Answer
    times: int | None


# How often the serving loop checks for shutdown: short, so stopping a fixture costs ~10 ms.
_POLL_S = 0.01


class FakeLLM:
    """A scripted chat-completions server on 127.0.0.1, serving from a background thread."""

    def __init__(
        self,
        *,
        port: int = 0,
        reject_json_schema: bool = False,
        reject_json_object: bool = False,
        reject_status: int = 400,
        max_recorded: int | None = None,
    ) -> None:
        """``reject_json_schema``: answer ``reject_status`` to json_schema requests, as servers
        without structured output do; ``reject_json_object``: to json_object ones (and
        json_schema) as well. ``max_recorded`` keeps only the latest requests (long load runs)."""
        self.reject_json_schema = reject_json_schema
        self.reject_json_object = reject_json_object
        self.reject_status = reject_status
        self._lock = threading.Lock()
        self._queue: list[Answer] = []
        self._rules: list[_Rule] = []
        self._default: Answer | None = None
        self._requests: deque[RecordedRequest] = deque(maxlen=max_recorded)
        self._served = 0
        self._stopping = threading.Event()
        self._server = _Server(("127.0.0.1", port), self)
        self._thread: threading.Thread | None = None

    # --- lifecycle -------------------------------------------------------------------------

    @property
    def port(self) -> int:
        return int(self._server.server_address[1])

    @property
    def url(self) -> str:
        """The base URL a client is configured with (ends in ``/v1``)."""
        return f"http://127.0.0.1:{self.port}/v1"

    def start(self) -> FakeLLM:
        self._thread = threading.Thread(
            target=self._server.serve_forever, kwargs={"poll_interval": _POLL_S}, daemon=True
        )
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving; delayed answers still pending are dropped at once."""
        self._stopping.set()
        if self._thread is not None:
            self._server.shutdown()
            self._thread.join(timeout=5)
            self._thread = None
        self._server.server_close()

    def __enter__(self) -> FakeLLM:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()

    # --- scripting -------------------------------------------------------------------------

    def queue(self, *answers: Answer) -> FakeLLM:
        """Answer the next requests with these, in order (after any matching rule)."""
        with self._lock:
            self._queue.extend(answers)
        return self

    script = queue

    def when(self, matcher: Matcher, answer: Answer, *, times: int | None = None) -> FakeLLM:
        """Answer requests whose last user message contains ``matcher`` (or for which the
        callable returns True) with ``answer``, ``times`` times (None: always)."""
        with self._lock:
            self._rules.append(_Rule(matcher, answer, times))
        return self

    def set_default(self, answer: Answer | None) -> FakeLLM:
        """Answer with this when no rule matches and the queue is empty."""
        with self._lock:
            self._default = answer
        return self

    def load_script(self, data: Mapping[str, Any]) -> FakeLLM:
        """Load a script in the JSON-file format described in the module docstring."""
        self.reject_json_schema = bool(data.get("reject_json_schema", False))
        self.reject_json_object = bool(data.get("reject_json_object", False))
        self.queue(*(reply_from_json(item) for item in data.get("queue", [])))
        for rule in data.get("rules", []):
            self.when(str(rule["match"]), reply_from_json(rule["answer"]), times=rule.get("times"))
        if "default" in data:
            self.set_default(reply_from_json(data["default"]))
        return self

    @property
    def requests(self) -> list[RecordedRequest]:
        """Every request received so far, rejected ones included (a copy)."""
        with self._lock:
            return list(self._requests)

    @property
    def served(self) -> int:
        """How many requests arrived, recorded or not."""
        with self._lock:
            return self._served

    @property
    def completion_requests(self) -> list[RecordedRequest]:
        return [r for r in self.requests if r.path.endswith("/chat/completions")]

    def clear(self) -> None:
        """Forget the recorded requests and the whole script."""
        with self._lock:
            self._requests.clear()
            self._served = 0
            self._queue.clear()
            self._rules.clear()
            self._default = None

    # --- serving (called on the server's threads) -------------------------------------------

    def _handle(self, handler: _Handler) -> None:
        # A scripted delay runs from here: the fake's own parsing and serialising happen
        # inside it, so a client's measured latency beyond the delay is the client's own.
        arrived = time.monotonic()
        length = int(handler.headers.get("Content-Length") or 0)
        raw = handler.rfile.read(length) if length else b""
        try:
            decoded = json.loads(raw) if raw else None
        except ValueError:
            decoded = None
        body = decoded if isinstance(decoded, dict) else None
        request = RecordedRequest(
            method=handler.command,
            path=handler.path,
            headers={k.lower(): v for k, v in handler.headers.items()},
            body=body,
        )
        with self._lock:
            self._requests.append(request)
            self._served += 1
            served = self._served
        if handler.command == "GET" and handler.path == "/_fake/stats":
            # How a load test asks a fake running in another process what it saw.
            _send_json(handler, 200, {"served": served})
            return
        if handler.command == "GET" and handler.path.rstrip("/").endswith("/v1/models"):
            _send_json(
                handler, 200, {"object": "list", "data": [{"id": "fake", "object": "model"}]}
            )
            return
        if handler.command != "POST" or not handler.path.endswith("/v1/chat/completions"):
            _send_json(handler, 404, _error_body(f"no route {handler.command} {handler.path}"))
            return
        if body is None:
            _send_json(handler, 400, _error_body("the body is not a JSON object"))
            return
        rejection = self._rejection(request.response_format)
        if rejection is not None:
            _send_json(handler, self.reject_status, rejection)
            return
        try:
            reply = _resolve(self._next_answer(body), body)
        except Exception as exc:  # a broken test callback must show up, not kill the thread
            _send_json(handler, 500, _error_body(f"fake_llm answer failed: {exc!r}"))
            return
        response = None if reply.kind == "drop" else _reply_response(reply, body)
        left = arrived + reply.delay_s - time.monotonic()
        if (left > 0 and self._stopping.wait(left)) or response is None:
            _drop(handler)
            return
        _send(handler, *response)

    def _rejection(self, response_format: str | None) -> dict[str, Any] | None:
        rejected = (response_format == "json_schema" and self.reject_json_schema) or (
            response_format in ("json_schema", "json_object") and self.reject_json_object
        )
        if not rejected:
            return None
        # The phrasing of OpenAI-style servers that lack structured output.
        return _error_body(
            f"response_format type '{response_format}' is not supported by this server",
            param="response_format",
        )

    def _next_answer(self, body: dict[str, Any]) -> Answer:
        with self._lock:
            for rule in self._rules:
                if rule.times == 0 or not _matches(rule.matcher, body):
                    continue
                if rule.times is not None:
                    rule.times -= 1
                return rule.answer
            if self._queue:
                return self._queue.pop(0)
            if self._default is not None:
                return self._default
        return Reply.error(500, _error_body("fake_llm: no scripted answer for this request"))


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    # Several load-test clients connect at once; the default backlog of 5 refuses some.
    request_queue_size = 128

    def __init__(self, address: tuple[str, int], fake: FakeLLM) -> None:
        self.fake = fake
        super().__init__(address, _Handler)

    def handle_error(self, request: Any, client_address: Any) -> None:
        # A client that timed out and closed its socket makes our late write fail: expected.
        pass


class _Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    # Buffered, so headers and body leave in one write at the flush (a client then reads the
    # whole answer at once); Nagle off all the same: with it, a response in two segments
    # waits for the client's delayed ACK, ~40 ms a keep-alive request.
    wbufsize = 1 << 16
    disable_nagle_algorithm = True

    def do_POST(self) -> None:
        cast(_Server, self.server).fake._handle(self)

    def do_GET(self) -> None:
        cast(_Server, self.server).fake._handle(self)

    def log_message(self, format: str, *args: Any) -> None:
        pass


def reply_from_json(spec: Mapping[str, Any]) -> Answer:
    """Build an answer from its JSON-file form (see the module docstring)."""
    delay = float(spec.get("delay_s", 0.0))
    reply: Reply
    if "json" in spec:
        reply = Reply.json(spec["json"])
    elif "text" in spec:
        reply = Reply.text(spec["text"])
    elif "error" in spec:
        reply = Reply.error(
            int(spec["error"]), spec.get("body", ""), retry_after=spec.get("retry_after")
        )
    elif spec.get("drop"):
        reply = Reply.dropped()
    elif "truncated" in spec:
        reply = Reply.truncated(spec["truncated"])
    elif spec.get("malformed"):
        reply = Reply.malformed()
    elif spec.get("copy_example"):
        return _copying(delay)
    else:
        raise ValueError(f"unknown answer {dict(spec)!r}")
    if "usage" in spec:
        prompt, completion = spec["usage"]
        reply = reply.with_usage(int(prompt), int(completion))
    return reply.with_delay(delay) if delay else reply


def _short_fact(text: str) -> dict[str, Any]:
    text = text.strip()
    negated = text.startswith("not ")
    if negated:
        text = text[4:].strip()
    name, _, rest = text.partition("(")
    args = [a.strip() for a in rest.rstrip(")").split(",") if a.strip()]
    fact: dict[str, Any] = {"predicate": name.strip(), "args": args}
    if negated:
        fact["negated"] = True
    return fact


def copy_worked_example(request: Mapping[str, Any]) -> Reply:
    """The worked example's answer, read back from the prompt's short form ("Example answer:"),
    whatever the task: a weak model copying its few-shot example. 500 when the prompt has none."""
    prompt = _prompt_text(request)
    _, found, after = prompt.partition("Example answer:\n")
    if not found:
        return Reply.error(500, "copy_worked_example: the prompt has no worked example")
    answer: dict[str, Any] = {"objects": [], "init": [], "goal": []}
    for line in after.splitlines():
        part, colon, rest = line.partition(": ")
        if not colon or part not in answer:
            break
        if part == "objects":
            for group in rest.split("; "):
                kind, _, names = group.partition(": ")
                answer["objects"] += [{"name": n.strip(), "type": kind.strip()}
                                      for n in names.split(",") if n.strip()]
        else:
            answer[part] = [_short_fact(f) for f in rest.split("; ") if f.strip()]
    return Reply.json(answer)


def estimate_usage_tokens(text: str) -> int:
    """The fake's own token count: about four characters a token (not the client's estimator)."""
    return (len(text) + 3) // 4


def _copying(delay_s: float) -> Callable[[Mapping[str, Any]], Reply]:
    def answer(request: Mapping[str, Any]) -> Reply:
        reply = copy_worked_example(request)
        return reply.with_delay(delay_s) if delay_s else reply
    return answer


def _resolve(answer: Answer, body: dict[str, Any]) -> Reply:
    value = answer(body) if callable(answer) else answer
    if isinstance(value, Reply):
        return value
    if isinstance(value, str):
        return Reply.text(value)
    return Reply.json(value)


def _matches(matcher: Matcher, body: dict[str, Any]) -> bool:
    if callable(matcher):
        return bool(matcher(body))
    return matcher in _last_user_message(body)


def _last_user_message(body: Mapping[str, Any]) -> str:
    messages = body.get("messages")
    if not isinstance(messages, list):
        return ""
    for message in reversed(messages):
        if isinstance(message, dict) and message.get("role") == "user":
            content = message.get("content")
            return content if isinstance(content, str) else json.dumps(content)
    return ""


def _prompt_text(body: Mapping[str, Any]) -> str:
    messages = body.get("messages")
    if not isinstance(messages, list):
        return ""
    return "\n".join(
        str(m.get("content", "")) for m in messages if isinstance(m, dict) and m.get("content")
    )


def _error_body(message: str, *, param: str | None = None) -> dict[str, Any]:
    return {"error": {"message": message, "type": "invalid_request_error", "param": param}}


_Response = tuple[int, bytes, str, Mapping[str, str]]
"""Status, body, content type and extra headers of an answer, ready to send."""


def _reply_response(reply: Reply, body: dict[str, Any]) -> _Response:
    """What a content or error reply sends (a dropped one sends nothing)."""
    if reply.kind == "error":
        headers = {"Retry-After": reply.retry_after} if reply.retry_after is not None else {}
        content_type = "application/json" if reply.body.lstrip().startswith("{") else "text/plain"
        return reply.status, reply.body.encode(), content_type, headers
    if reply.usage is not None:
        prompt_tokens, completion_tokens = reply.usage
    else:
        prompt_tokens = estimate_usage_tokens(_prompt_text(body))
        completion_tokens = estimate_usage_tokens(reply.content or "")
    completion = {
        "id": f"chatcmpl-fake-{time.monotonic_ns()}",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": str(body.get("model", "fake")),
        "choices": [
            {
                "index": 0,
                "message": {"role": "assistant", "content": reply.content},
                "finish_reason": reply.finish_reason,
            }
        ],
        "usage": {
            "prompt_tokens": prompt_tokens,
            "completion_tokens": completion_tokens,
            "total_tokens": prompt_tokens + completion_tokens,
        },
    }
    return reply.status, json.dumps(completion).encode(), "application/json", {}


def _send_json(handler: _Handler, status: int, payload: Any) -> None:
    _send(handler, status, json.dumps(payload).encode(), "application/json", {})


def _send(
    handler: _Handler, status: int, data: bytes, content_type: str, headers: Mapping[str, str]
) -> None:
    try:
        handler.send_response(status)
        handler.send_header("Content-Type", content_type)
        handler.send_header("Content-Length", str(len(data)))
        for name, value in headers.items():
            handler.send_header(name, value)
        handler.end_headers()
        handler.wfile.write(data)
        handler.wfile.flush()
    except OSError:  # the client gave up (its timeout) and closed the socket
        handler.close_connection = True


def _drop(handler: _Handler) -> None:
    handler.close_connection = True
    with contextlib.suppress(OSError):
        handler.connection.shutdown(socket.SHUT_RDWR)


@pytest.fixture
def fake_llm() -> Iterator[FakeLLM]:
    """A started FakeLLM, stopped after the test."""
    with FakeLLM() as fake:
        yield fake


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Scripted OpenAI-compatible chat server.")
    parser.add_argument("--port", type=int, default=0, help="0 picks a free port")
    parser.add_argument("--script", type=Path, help="JSON script file (see module docstring)")
    parser.add_argument("--reject-json-schema", action="store_true")
    parser.add_argument("--reject-json-object", action="store_true")
    parser.add_argument(
        "--max-recorded", type=int, default=1000, help="requests kept in memory (latest)"
    )
    args = parser.parse_args(argv)
    fake = FakeLLM(port=args.port, max_recorded=args.max_recorded)
    if args.script is not None:
        fake.load_script(json.loads(args.script.read_text(encoding="utf-8")))
    fake.reject_json_schema = fake.reject_json_schema or args.reject_json_schema
    fake.reject_json_object = fake.reject_json_object or args.reject_json_object
    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    signal.signal(signal.SIGINT, lambda *_: done.set())
    with fake:
        print(f"listening on {fake.url}", flush=True)
        while not done.wait(0.2):  # a timed wait keeps the main thread responsive to signals
            pass
        print(f"served {fake.served} requests", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
