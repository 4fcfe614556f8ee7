"""Tolerant reading of a JSON answer out of an LLM's message content.

Models without (or ignoring) structured output wrap their JSON in code fences, put prose before or
after it, leave trailing commas, or emit a reasoning block first. ``extract_json`` accepts those
and nothing looser: truncated or malformed JSON is an error with a reason, never guessed at, since
a wrong extraction that parses is worse than a parse error the slow system can repair.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from typing import Any

from app.llm.errors import JSONExtractionError

# A fenced block; an unclosed fence (the answer was cut off) runs to the end of the text.
_FENCE = re.compile(r"```[^\n`]*\n?(.*?)(?:```|\Z)", re.DOTALL)

# Reasoning models (Qwen3, DeepSeek-R1 via vLLM/Ollama) may put "<think>...</think>" in the
# content; some chat templates drop the opening tag, so everything up to the last closing tag goes.
_THINK_END = "</think>"

_OPENERS = {"{": "}", "[": "]"}
_CLOSERS = frozenset(_OPENERS.values())

# Bracket pairs in prose ("[see above]") are candidates too; past this many, give up scanning
# rather than go quadratic on pathological text.
_MAX_CANDIDATES = 64


MAX_DEPTH = 64
"""Deeper JSON is refused: an extraction is 4 levels deep, and parsing or storing a value nested
thousands deep overflows the stack."""


def _scan(text: str, start: int = 0) -> Iterator[tuple[int, str, bool]]:
    """Yield each character from ``start`` with whether it is structural: outside every JSON
    string (quotes and string contents are not)."""
    in_string = escaped = False
    for index in range(start, len(text)):
        char = text[index]
        if in_string:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                in_string = False
            yield index, char, False
        elif char == '"':
            in_string = True
            yield index, char, False
        else:
            yield index, char, True


# A JSON string (escapes included), or an unclosed one running to the end of the text.
_STRING = re.compile(r'"(?:[^"\\]|\\.?)*(?:"|\Z)', re.DOTALL)
_BRACKET = re.compile(r"[\[\]{}]")


def _depth(text: str) -> int:
    """The deepest bracket nesting outside strings (a cheap bound, checked before parsing).
    Regular expressions do the character work: this runs on every answer."""
    depth = best = 0
    for match in _BRACKET.finditer(_STRING.sub("", text)):
        if match.group() in "[{":
            depth += 1
            best = max(best, depth)
        else:
            depth = max(depth - 1, 0)
    return best


def extract_json(text: str) -> Any:
    """Return the one JSON value in ``text``; raise JSONExtractionError (a ValueError) if none."""
    body = _strip_reasoning(text).strip().lstrip("\ufeff").strip()
    if not body:
        raise JSONExtractionError("empty response")
    if _depth(body) > MAX_DEPTH:
        raise JSONExtractionError(f"the answer nests deeper than {MAX_DEPTH} levels")
    reasons: list[str] = []
    try:
        return _loads_lenient(body)
    except ValueError as exc:
        reasons.append(str(exc))
    for match in _FENCE.finditer(body):
        block = match.group(1).strip()
        if not block:
            continue
        try:
            return _loads_lenient(block)
        except ValueError as exc:
            reasons.append(f"in code fence: {exc}")
    return _single_embedded_value(body, reasons)


def _strip_reasoning(text: str) -> str:
    end = text.rfind(_THINK_END)
    return text[end + len(_THINK_END) :] if end >= 0 else text


def _single_embedded_value(body: str, reasons: list[str]) -> Any:
    spans, truncated_at = _balanced_spans(body)
    values: list[Any] = []
    object_error: str | None = None
    for start, end in spans:
        try:
            values.append(_loads_lenient(body[start:end]))
        except ValueError as exc:
            if body[start] == "{" and object_error is None:
                object_error = f"malformed JSON at offset {start}: {exc}"
    if values:
        first = values[0]
        if all(value == first for value in values[1:]):
            return first
        raise JSONExtractionError(f"ambiguous: {len(values)} different JSON values in the text")
    if truncated_at is not None:
        opener = body[truncated_at]
        raise JSONExtractionError(
            f"truncated JSON: the {opener!r} at offset {truncated_at} is never closed"
        )
    if object_error is not None:
        raise JSONExtractionError(object_error)
    if reasons and body[0] in _OPENERS:
        raise JSONExtractionError(f"malformed JSON: {reasons[0]}")
    raise JSONExtractionError("no JSON object or array in the response")


def _balanced_spans(body: str) -> tuple[list[tuple[int, int]], int | None]:
    """Return the (start, end) of each top-level bracketed span, and where one is left open."""
    spans: list[tuple[int, int]] = []
    index = 0
    while index < len(body) and len(spans) < _MAX_CANDIDATES:
        if body[index] not in _OPENERS:
            index += 1
            continue
        end = _span_end(body, index)
        if end is None:
            return spans, index
        if end < 0:  # mismatched closer: not JSON from here, try the next opener
            index += 1
            continue
        spans.append((index, end))
        index = end
    return spans, None


def _span_end(body: str, start: int) -> int | None:
    """Return the index after the closer of ``body[start]``; -1 on a mismatch, None if open."""
    expected: list[str] = []
    for index, char, structural in _scan(body, start):
        if not structural:
            continue
        if char in _OPENERS:
            expected.append(_OPENERS[char])
        elif char in _CLOSERS:
            if char != expected.pop():
                return -1
            if not expected:
                return index + 1
    return None


def _loads_lenient(text: str) -> Any:
    """Parse ``text`` as JSON, forgiving trailing commas only; raise ValueError with the reason."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        reason = f"{exc.msg} at line {exc.lineno} column {exc.colno}"
    repaired = _drop_trailing_commas(text)
    if repaired != text:
        try:
            return json.loads(repaired)
        except json.JSONDecodeError:
            pass
    raise ValueError(reason)


def _drop_trailing_commas(text: str) -> str:
    out: list[str] = []
    for index, char, structural in _scan(text):
        if structural and char == ",":
            ahead = index + 1
            while ahead < len(text) and text[ahead].isspace():
                ahead += 1
            if ahead < len(text) and text[ahead] in _CLOSERS:
                continue
        out.append(char)
    return "".join(out)
