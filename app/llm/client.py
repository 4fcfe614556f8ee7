"""(Whole: the output-mode fallback, retries and the call record share one request's state.)

One async client for OpenAI-compatible chat-completions servers (OpenAI, vLLM, Ollama,
llama.cpp server, LM Studio).

Structured output degrades gracefully: JSON Schema where the server supports it, else
``json_object``, else plain text with the schema in the prompt; the mode that works is remembered
in the client, so only the first call to a server pays for the fallback. Transient faults (429,
5xx, timeouts, dropped connections) are retried with backoff, within the call's budget where it
has one (``LLMConfig.budget_s``); every call sends a ``max_tokens`` bound
(``completion_token_bound``). Nothing raises for HTTP or parse problems, the returned
``LLMCallRecord`` says what happened.
"""

from __future__ import annotations

import asyncio
import json
import math
import random
import re
import time
from collections.abc import Awaitable, Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from typing import Any

import httpx

from app.llm.errors import JSONExtractionError
from app.llm.json_repair import extract_json
from app.llm.records import LLMCallRecord, LLMTimeout, ResponseFormat
from app.llm.retry import MIN_TRY_S, backoff_delay, is_transient_status, retry_after_delay
from app.llm.tokens import DEFAULT_MAX_COMPLETION_TOKENS, completion_token_bound, estimate_tokens

# Callers import the whole public API from here as well as from ``app.llm``.
__all__ = [
    "LLMCallRecord",
    "LLMClient",
    "LLMConfig",
    "ResponseFormat",
    "estimate_tokens",
    "extract_json",
]

Sleep = Callable[[float], Awaitable[None]]
Clock = Callable[[], float]
Messages = Sequence[Mapping[str, str]]

# Most capable first; a rejection moves one step down.
_MODES: tuple[ResponseFormat, ...] = ("json_schema", "json_object", "text")

# Words a server's 400/422 uses when it is the response_format it rejects (OpenAI, vLLM,
# llama.cpp, Ollama and LM Studio phrasings).
_FORMAT_WORDS = re.compile(
    r"response_format|json_schema|json_object|structured|guided", re.IGNORECASE
)

# OpenAI accepts only these characters (64 at most) in a json_schema name.
_SCHEMA_NAME_BAD = re.compile(r"[^A-Za-z0-9_-]")

# An error body is kept in the record up to this length: enough to read the server's reason.
_ERROR_BODY_CHARS = 500

_SCHEMA_INSTRUCTION = (
    "Answer with one JSON object and nothing else: no prose, no code fences. "
    "It must conform to this JSON Schema:\n"
)
_JSON_INSTRUCTION = "Answer with one JSON object and nothing else: no prose, no code fences."


@dataclass(frozen=True)
class LLMConfig:
    base_url: str
    """Up to the version, e.g. ``http://host:8000/v1``; ``/chat/completions`` is appended."""
    model: str
    api_key: str | None = None
    timeout_s: float = 60.0
    """Per attempt, whole request and response included."""
    max_retries: int = 3
    temperature: float = 0.0
    max_tokens: int = DEFAULT_MAX_COMPLETION_TOKENS
    """The most any call asks for; each call's own bound is ``completion_token_bound``'s."""
    budget_s: float | None = None
    """The whole call, every try, backoff and format fallback included, ends within this (each
    try's timeout is cut to what is left). None: only ``timeout_s`` and the retries bound it."""
    retry_timeouts: bool = True
    """False: a timed-out try ends the call (a stalled model is not waited on twice)."""

    def __post_init__(self) -> None:
        if not self.base_url.strip():
            raise ValueError("LLMConfig.base_url is empty")
        if not self.model.strip():
            raise ValueError("LLMConfig.model is empty")
        if self.timeout_s <= 0:
            raise ValueError(f"LLMConfig.timeout_s must be positive, not {self.timeout_s}")
        if self.max_retries < 0:
            raise ValueError(f"LLMConfig.max_retries must be >= 0, not {self.max_retries}")
        if self.max_tokens < 1:
            raise ValueError(f"LLMConfig.max_tokens must be positive, not {self.max_tokens}")
        if self.budget_s is not None and not self.budget_s > 0:
            raise ValueError(f"LLMConfig.budget_s must be positive, not {self.budget_s}")


@dataclass(frozen=True)
class _Answer:
    """The outcome of one HTTP attempt."""

    status_code: int | None
    content: str | None = None
    error: str | None = None
    transient: bool = False
    timeout: LLMTimeout | None = None
    """Set when no answer came within the try's (possibly budget-cut) timeout."""
    retry_after_s: float | None = None
    prompt_tokens: int | None = None
    completion_tokens: int | None = None
    finish_reason: str | None = None
    body_text: str = ""


@dataclass
class _FormatMemory:
    """What one server+model is known to accept (mutable, held by one client)."""

    start: int = 0
    """Index into _MODES of the first mode to try: the modes above it were rejected."""
    confirmed: set[ResponseFormat] = field(default_factory=set)
    """Modes that have produced an answer; a plain 400 in one of them is not a rejection."""


class LLMClient:
    """Chat-completions calls against one configured server and model.

    ``http`` is shared and owned by the caller (one per process); this client never closes it.
    """

    def __init__(
        self,
        config: LLMConfig,
        http: httpx.AsyncClient,
        *,
        sleep: Sleep = asyncio.sleep,
        clock: Clock = time.monotonic,
        rng: random.Random | None = None,
    ) -> None:
        """``sleep`` and ``clock`` go together: the budget is read on ``clock``, the backoff
        waited with ``sleep``."""
        self._config = config
        self._http = http
        self._sleep = sleep
        self._clock = clock
        self._rng = rng if rng is not None else random.Random()
        self._url = config.base_url.rstrip("/") + "/chat/completions"
        # Keyed by server and model although one client has one config: the key is what the
        # knowledge is about, and it keeps working if configs are ever swapped per call.
        self._formats: dict[tuple[str, str], _FormatMemory] = {}

    @property
    def config(self) -> LLMConfig:
        return self._config

    def known_format(self) -> ResponseFormat:
        """Return the structured-output mode the next schema call will try first."""
        return _MODES[self._memory().start]

    def max_tokens_for(self, schema: dict[str, Any] | None, task_chars: int) -> int:
        """Return the ``max_tokens`` a call for this schema and task size sends."""
        return completion_token_bound(schema, task_chars, ceiling=self._config.max_tokens)

    async def complete_json(
        self,
        messages: Messages,
        *,
        schema: dict[str, Any] | None,
        schema_name: str = "extraction",
        on_waiting: Callable[[], None] | None = None,
        task_chars: int | None = None,
    ) -> LLMCallRecord:
        """Ask for a JSON answer (conforming to ``schema`` where given) and parse it tolerantly.

        Never raises for HTTP or parse problems: see the record's ``error`` and ``parse_error``.
        ``on_waiting`` is called when the call first waits: its request is sent, or it sleeps
        before a retry (it may be called again later). ``task_chars``, the size of the text the
        answer reads, sets ``max_tokens`` (``max_tokens_for``); None: the last user message's.
        """
        started_at = datetime.now(UTC)
        clock = time.perf_counter()
        ends_at = self._ends_at()
        max_tokens = self.max_tokens_for(schema, _task_chars(messages, task_chars))
        memory = self._memory()
        first = max(memory.start, 0 if schema is not None else 1)
        index = first
        retries = 0
        while True:
            mode = _MODES[index]
            sent = _with_instruction(messages, mode, schema)
            payload = self._payload(sent, _response_format(mode, schema, schema_name),
                                    max_tokens)
            answer, used = await self._post_with_retries(payload, ends_at, on_waiting)
            retries += used
            if index + 1 < len(_MODES) and _rejects_format(answer, mode, memory):
                if self._left(ends_at) < MIN_TRY_S:
                    answer = replace(answer, error=f"{answer.error}; no time left in the call's "
                                     f"{self._config.budget_s:g} s budget to try another "
                                     "response_format")
                    break
                index += 1
                continue
            break
        if answer.error is None:
            memory.confirmed.add(mode)
            if index > first:
                memory.start = index
        return self._record(
            sent, mode, answer, retries=retries, started_at=started_at, clock=clock, parse=True,
            max_tokens=max_tokens,
        )

    async def complete_text(self, messages: Messages, *,
                            task_chars: int | None = None) -> LLMCallRecord:
        """Ask for a plain-text answer (a plan, PDDL); ``parsed`` stays None. ``task_chars``: as
        ``complete_json``'s."""
        started_at = datetime.now(UTC)
        clock = time.perf_counter()
        ends_at = self._ends_at()
        max_tokens = self.max_tokens_for(None, _task_chars(messages, task_chars))
        sent = tuple(dict(message) for message in messages)
        answer, retries = await self._post_with_retries(self._payload(sent, None, max_tokens),
                                                        ends_at)
        return self._record(
            sent, "text", answer, retries=retries, started_at=started_at, clock=clock,
            parse=False, max_tokens=max_tokens,
        )

    def _ends_at(self) -> float | None:
        budget = self._config.budget_s
        return None if budget is None else self._clock() + budget

    def _left(self, ends_at: float | None) -> float:
        return math.inf if ends_at is None else ends_at - self._clock()

    def _memory(self) -> _FormatMemory:
        key = (self._config.base_url, self._config.model)
        return self._formats.setdefault(key, _FormatMemory())

    def _payload(
        self, messages: tuple[dict[str, str], ...], response_format: dict[str, Any] | None,
        max_tokens: int,
    ) -> dict[str, Any]:
        payload: dict[str, Any] = {
            "model": self._config.model,
            "messages": list(messages),
            "temperature": self._config.temperature,
            "stream": False,
            "max_tokens": max_tokens,
        }
        if response_format is not None:
            payload["response_format"] = response_format
        return payload

    async def _post_with_retries(
        self, payload: dict[str, Any], ends_at: float | None,
        on_waiting: Callable[[], None] | None = None,
    ) -> tuple[_Answer, int]:
        retries = 0
        while True:
            left = self._left(ends_at)
            # The floor keeps the timeout positive should the clock pass the end meanwhile.
            answer = await self._post_once(payload, on_waiting,
                                           timeout_s=max(min(self._config.timeout_s, left), 0.01))
            if not answer.transient or retries >= self._config.max_retries:
                return answer, retries
            if answer.timeout is not None and not self._config.retry_timeouts:
                return replace(answer, error=f"{answer.error}; a timed-out try is not "
                               "repeated within this call"), retries
            delay = answer.retry_after_s
            if delay is not None and delay > self._config.timeout_s:
                # Waiting longer than a whole call may take would hold the caller (an HTTP
                # request, on the fast path) past its budget: give up now, as a transient fault.
                return replace(answer, error=f"{answer.error}; the server asks to retry after "
                               f"{delay:.0f} s, longer than the call's {self._config.timeout_s:g} s "
                               "budget"), retries
            if delay is None:
                delay = backoff_delay(retries, self._rng)
            if self._left(ends_at) - delay < MIN_TRY_S:
                return replace(answer, error=f"{answer.error}; no time left in the call's "
                               f"{self._config.budget_s:g} s budget for another try"), retries
            if on_waiting is not None:
                on_waiting()
            await self._sleep(delay)
            retries += 1

    async def _post_once(
        self, payload: dict[str, Any], on_waiting: Callable[[], None] | None, *,
        timeout_s: float,
    ) -> _Answer:
        cut = timeout_s < self._config.timeout_s
        headers = {"Accept": "application/json"}
        if self._config.api_key:
            headers["Authorization"] = f"Bearer {self._config.api_key}"
        extensions = {} if on_waiting is None else {"trace": _on_request_sent(on_waiting)}
        try:
            # httpx's timeout bounds each phase (connect, each read); the outer one bounds the
            # whole attempt, so a server trickling bytes cannot stretch it.
            async with asyncio.timeout(timeout_s):
                response = await self._http.post(
                    self._url, json=payload, headers=headers, timeout=timeout_s,
                    extensions=extensions,
                )
        except (httpx.TimeoutException, TimeoutError):
            budget_s = self._config.budget_s
            if cut and budget_s is not None:
                error = (f"timeout after {timeout_s:.1f} s, the end of the call's "
                         f"{budget_s:g} s budget")
                timeout = LLMTimeout(limit_s=budget_s, budget=True)
            else:
                error = f"timeout after {timeout_s:g} s"
                timeout = LLMTimeout(limit_s=self._config.timeout_s, budget=False)
            return _Answer(None, error=error, transient=True, timeout=timeout)
        except (httpx.UnsupportedProtocol, httpx.LocalProtocolError, httpx.InvalidURL) as exc:
            return _Answer(None, error=f"bad request to {self._url}: {exc}")
        except httpx.TransportError as exc:
            return _Answer(None, error=f"connection error: {_describe(exc)}", transient=True)
        return _read_response(response)

    def _record(
        self,
        sent: tuple[dict[str, str], ...],
        mode: ResponseFormat,
        answer: _Answer,
        *,
        retries: int,
        started_at: datetime,
        clock: float,
        parse: bool,
        max_tokens: int,
    ) -> LLMCallRecord:
        parsed: Any | None = None
        parse_error: str | None = None
        if parse and answer.error is None and answer.content is not None:
            try:
                parsed = extract_json(answer.content)
            except JSONExtractionError as exc:
                parse_error = exc.reason
                if answer.finish_reason == "length":
                    parse_error += (f" (the answer hit max_tokens={max_tokens}: "
                                    "finish_reason=length)")
            if parsed is not None and not _storable(parsed):
                # A lone surrogate ("\ud800") cannot be stored or encoded: refuse the answer
                # like any unreadable one, rather than fail the history write that keeps it.
                parsed = None
                parse_error = ("the answer holds text that is not valid UTF-8 (a lone UTF-16 "
                               "surrogate)")
        return LLMCallRecord(
            model=self._config.model,
            base_url=self._config.base_url,
            messages=sent,
            response_format=mode,
            raw_response=None if answer.content is None else _printable(answer.content),
            parsed=parsed,
            parse_error=parse_error,
            prompt_tokens=answer.prompt_tokens,
            completion_tokens=answer.completion_tokens,
            latency_s=time.perf_counter() - clock,
            retries=retries,
            status_code=answer.status_code,
            error=answer.error,
            started_at=started_at,
            transient=answer.transient,
            finish_reason=answer.finish_reason,
            max_tokens=max_tokens,
            timeout=answer.timeout,
        )


def _storable(value: Any) -> bool:
    """Tell whether ``value`` (parsed JSON) encodes as UTF-8: it holds no lone surrogate."""
    try:
        json.dumps(value, ensure_ascii=False).encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def _printable(text: str) -> str:
    """``text`` with any lone surrogate written as its escape, so that it can be stored."""
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


def _response_format(
    mode: ResponseFormat, schema: dict[str, Any] | None, schema_name: str
) -> dict[str, Any] | None:
    if mode == "json_schema":
        name = _SCHEMA_NAME_BAD.sub("_", schema_name)[:64] or "extraction"
        return {
            "type": "json_schema",
            "json_schema": {"name": name, "schema": schema, "strict": True},
        }
    if mode == "json_object":
        return {"type": "json_object"}
    return None


def _with_instruction(
    messages: Messages, mode: ResponseFormat, schema: dict[str, Any] | None
) -> tuple[dict[str, str], ...]:
    """Return the messages to send: with json_schema as given, else with the schema in the prompt.

    json_object only guarantees syntax (and OpenAI wants the word JSON in the prompt), so it gets
    the instruction too. It goes into the first system message, or a new one in front: several
    chat templates refuse a system message anywhere but first.
    """
    sent = [dict(message) for message in messages]
    if mode == "json_schema":
        return tuple(sent)
    if schema is None:
        instruction = _JSON_INSTRUCTION
    else:
        instruction = _SCHEMA_INSTRUCTION + json.dumps(schema, indent=1, sort_keys=True)
    if sent and sent[0].get("role") == "system":
        sent[0]["content"] = f"{sent[0].get('content', '')}\n\n{instruction}".lstrip()
    else:
        sent.insert(0, {"role": "system", "content": instruction})
    return tuple(sent)


def _task_chars(messages: Messages, task_chars: int | None) -> int:
    """The size of the text an answer reads: as given, else the last user message's (where the
    prompts put the task; the system message is the same for every task)."""
    if task_chars is not None:
        return task_chars
    for message in reversed(messages):
        if message.get("role") == "user":
            return len(message.get("content", ""))
    return 0


def _rejects_format(answer: _Answer, mode: ResponseFormat, memory: _FormatMemory) -> bool:
    """Return whether an answer says the server does not support this response_format."""
    if answer.status_code not in (400, 422) or mode == "text":
        return False
    if _FORMAT_WORDS.search(answer.body_text):
        return True
    # Some servers answer an unknown response_format with a bare 400; until json_schema has
    # worked once, a 400 to it is taken as that.
    return answer.status_code == 400 and mode == "json_schema" and mode not in memory.confirmed


def _read_response(response: httpx.Response) -> _Answer:
    status = response.status_code
    text = response.text
    if status >= 400 or status < 200:
        transient = is_transient_status(status)
        return _Answer(
            status,
            error=f"HTTP {status}: {_excerpt(text)}",
            transient=transient,
            retry_after_s=retry_after_delay(response.headers) if transient else None,
            body_text=text,
        )
    try:
        body = response.json()
    except ValueError:
        return _Answer(status, error=f"response is not JSON: {_excerpt(text)}", body_text=text)
    return _read_completion(status, body, text)


def _read_completion(status: int, body: Any, text: str) -> _Answer:
    usage = body.get("usage") if isinstance(body, dict) else None
    prompt_tokens = _int_or_none(usage.get("prompt_tokens")) if isinstance(usage, dict) else None
    completion_tokens = (
        _int_or_none(usage.get("completion_tokens")) if isinstance(usage, dict) else None
    )
    choices = body.get("choices") if isinstance(body, dict) else None
    if not isinstance(choices, list) or not choices or not isinstance(choices[0], dict):
        reason = body.get("error") if isinstance(body, dict) and "error" in body else "no choices"
        return _Answer(status, error=f"no answer in the response: {_excerpt(str(reason))}")
    choice = choices[0]
    finish_reason = choice.get("finish_reason")
    message = choice.get("message")
    content = message.get("content") if isinstance(message, dict) else None
    error: str | None = None
    if not isinstance(content, str):
        refusal = message.get("refusal") if isinstance(message, dict) else None
        error = f"model refused: {refusal}" if refusal else "the answer has no message content"
        content = None
    return _Answer(
        status,
        content=content,
        error=error,
        prompt_tokens=prompt_tokens,
        completion_tokens=completion_tokens,
        finish_reason=finish_reason if isinstance(finish_reason, str) else None,
        body_text=text,
    )


def _int_or_none(value: Any) -> int | None:
    return value if isinstance(value, int) and not isinstance(value, bool) else None


def _excerpt(text: str) -> str:
    text = text.strip()
    return text if len(text) <= _ERROR_BODY_CHARS else text[:_ERROR_BODY_CHARS] + "…"


def _describe(exc: Exception) -> str:
    detail = str(exc)
    return f"{type(exc).__name__}: {detail}" if detail else type(exc).__name__


def _on_request_sent(
    callback: Callable[[], None],
) -> Callable[[str, dict[str, Any]], Awaitable[None]]:
    """An httpcore ``trace`` extension that calls ``callback`` once the request body is sent
    (HTTP/1.1 and HTTP/2 name that event alike)."""

    async def trace(event: str, info: dict[str, Any]) -> None:
        if event.endswith("send_request_body.complete"):
            callback()

    return trace
