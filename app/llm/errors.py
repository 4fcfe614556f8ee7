"""Errors of the LLM client.

The client itself never raises for HTTP or parse problems: they are recorded in the
``LLMCallRecord``. These types exist for the callers that want to turn a failed record into an
exception (``LLMCallRecord.raise_for_error``), and for the tolerant JSON parser.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from app.llm.records import LLMCallRecord


class LLMError(Exception):
    """Base of every error raised by ``app.llm``."""

    code = "llm_error"


class JSONExtractionError(LLMError, ValueError):
    """A response text holds no JSON value the tolerant parser can read; ``reason`` says why."""

    code = "llm_parse_error"

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class LLMCallError(LLMError):
    """A call ended without an answer (HTTP error, bad body, refused); ``record`` holds it all."""

    code = "llm_call_failed"

    def __init__(self, record: LLMCallRecord) -> None:
        super().__init__(f"LLM call to {record.model} at {record.base_url} failed: {record.error}")
        self.record = record


class LLMTransientError(LLMCallError):
    """The final failure was a fault that may clear (429, 5xx, timeout, connection): retry later."""

    code = "llm_transient"
