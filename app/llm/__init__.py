"""OpenAI-compatible LLM client: structured output with fallbacks, retries, call records."""

from app.llm.client import LLMClient, LLMConfig
from app.llm.errors import JSONExtractionError, LLMError
from app.llm.json_repair import extract_json
from app.llm.records import (
    LLMCallError,
    LLMCallRecord,
    LLMTimeout,
    LLMTransientError,
    ResponseFormat,
)
from app.llm.tokens import estimate_tokens

__all__ = [
    "JSONExtractionError",
    "LLMCallError",
    "LLMCallRecord",
    "LLMClient",
    "LLMConfig",
    "LLMError",
    "LLMTimeout",
    "LLMTransientError",
    "ResponseFormat",
    "estimate_tokens",
    "extract_json",
]
