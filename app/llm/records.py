"""The record every LLM call returns: what was sent, what came back exactly, and what it cost.

Records are stored as they are (``to_json``) so a dashboard or an engineer can replay a call.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from typing import Any, Literal

from app.llm.errors import LLMError

ResponseFormat = Literal["json_schema", "json_object", "text"]


@dataclass(frozen=True)
class LLMTimeout:
    """How a call that ended on a timeout (its last try got no answer in time) ran out of time."""

    limit_s: float
    """The limit that ran out: the call's ``budget_s`` where ``budget``, else a try's
    ``timeout_s``."""
    budget: bool
    """True: the call's whole budget ran out, cutting its last try short; False: the try's own
    timeout did."""

    def to_json(self) -> dict[str, Any]:
        return {"limit_s": self.limit_s, "budget": self.budget}


@dataclass(frozen=True)
class LLMCallRecord:
    model: str
    base_url: str
    messages: tuple[dict[str, str], ...]
    """The messages of the final attempt as sent (schema instruction included where added)."""
    response_format: ResponseFormat
    """The structured-output mode of the final attempt."""
    raw_response: str | None
    """The message content exactly as returned; None when no answer came."""
    parsed: Any | None
    parse_error: str | None
    prompt_tokens: int | None
    completion_tokens: int | None
    latency_s: float
    """Wall time of the whole call: every attempt, fallback and backoff included."""
    retries: int
    """Attempts repeated after a transient fault (format fallbacks are not retries)."""
    status_code: int | None
    """HTTP status of the final attempt; None when no response came (timeout, connection)."""
    error: str | None
    started_at: datetime
    transient: bool = False
    """Whether the final failure was a fault that may clear (429, 5xx, timeout, connection)."""
    finish_reason: str | None = None
    max_tokens: int | None = None
    """The completion-token bound the call sent."""
    timeout: LLMTimeout | None = None
    """Set when the call ended because no answer came in time; None otherwise."""

    @property
    def ok(self) -> bool:
        """Whether an answer came and, for JSON calls, parsed."""
        return self.error is None and self.parse_error is None

    def raise_for_error(self) -> None:
        """Raise LLMTransientError or LLMCallError if the call failed; parse errors do not."""
        if self.error is None:
            return
        raise LLMTransientError(self) if self.transient else LLMCallError(self)

    def to_json(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "base_url": self.base_url,
            "messages": [dict(message) for message in self.messages],
            "response_format": self.response_format,
            "raw_response": self.raw_response,
            "parsed": self.parsed,
            "parse_error": self.parse_error,
            "prompt_tokens": self.prompt_tokens,
            "completion_tokens": self.completion_tokens,
            "latency_s": self.latency_s,
            "retries": self.retries,
            "status_code": self.status_code,
            "error": self.error,
            "transient": self.transient,
            "finish_reason": self.finish_reason,
            "max_tokens": self.max_tokens,
            "timeout": None if self.timeout is None else self.timeout.to_json(),
            "started_at": self.started_at.isoformat(),
        }


class LLMCallError(LLMError):
    """A call ended without an answer (HTTP error, bad body, refused); ``record`` holds it all."""

    code = "llm_call_failed"

    def __init__(self, record: LLMCallRecord) -> None:
        super().__init__(f"LLM call to {record.model} at {record.base_url} failed: {record.error}")
        self.record = record


class LLMTransientError(LLMCallError):
    """The final failure was a fault that may clear (429, 5xx, timeout, connection): retry later."""

    code = "llm_transient"
