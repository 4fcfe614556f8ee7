"""Errors of the LLM client.

The client itself never raises for HTTP or parse problems: they are recorded in the
``LLMCallRecord``. The base is here, with the tolerant JSON parser's error; the errors a failed
record is raised as (``LLMCallRecord.raise_for_error``) live with the record, which they carry.
"""

from __future__ import annotations


class LLMError(Exception):
    """Base of every error raised by ``app.llm``."""

    code = "llm_error"


class JSONExtractionError(LLMError, ValueError):
    """A response text holds no JSON value the tolerant parser can read; ``reason`` says why."""

    code = "llm_parse_error"

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason
