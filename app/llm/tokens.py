"""A tokenizer-free token estimate, for prompt-size reporting, and the completion-token bound
every call sends.

Real BPE tokenizers give about four characters a token in English prose but nearly one token a
punctuation mark in JSON, so neither a character count nor a word count alone is close on both.
The mean of the two is within ~20 % of cl100k on both kinds of text, which is enough to report
prompt sizes; billing numbers come from the server's ``usage``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

# A word (letters, digits, underscore) or one punctuation mark: pieces a tokenizer rarely merges.
_PIECE = re.compile(r"\w+|[^\w\s]")

_CHARS_PER_TOKEN = 4.0


def estimate_tokens(text: str) -> int:
    """Return an estimate of the tokens in ``text`` (0 for empty text, at least 1 otherwise)."""
    if not text:
        return 0
    pieces = sum(1 for _ in _PIECE.finditer(text))
    estimate = round((len(text) / _CHARS_PER_TOKEN + pieces) / 2)
    return max(1, estimate)


# The bound's terms, measured on the shared bench's ground truths written as indented JSON (the
# most verbose way a model answers): blocksworld needs ~1.2 tokens a task character, floortile
# ~4.4 and termes ~8 (a two-line text names a grid whose every cell and neighbour is a fact).
COMPLETION_BASE_TOKENS = 1024
"""The answer's skeleton and a short task's facts."""
COMPLETION_TOKENS_PER_CHAR = 8.0
"""Tokens a task character may need in the answer, at most (termes, above)."""
DEFAULT_MAX_COMPLETION_TOKENS = 8192
"""The default ceiling: what models with an 8k window can still return."""
# Prose the schema lets the model write (a repair's "analysis") costs about this many characters
# a token; 3 rather than 4 leaves room for names and punctuation.
_FREE_TEXT_CHARS_PER_TOKEN = 3.0


def completion_token_bound(
    schema: Mapping[str, Any] | None, task_chars: int, *,
    ceiling: int = DEFAULT_MAX_COMPLETION_TOKENS,
) -> int:
    """Return the ``max_tokens`` a call sends, so that a model that loops stops.

    ``COMPLETION_BASE_TOKENS`` + ``COMPLETION_TOKENS_PER_CHAR`` a character of the task (the
    facts the answer lists grow with the text it reads) + the free text the schema allows outside
    its arrays (a string's ``maxLength``, e.g. the repair's analysis), at most ``ceiling``.
    ``schema`` None (a text answer) adds nothing for the schema.
    """
    if ceiling < 1:
        raise ValueError(f"the max_tokens ceiling must be positive, not {ceiling}")
    free_text = _free_text_tokens(schema) if schema is not None else 0.0
    wanted = COMPLETION_BASE_TOKENS + free_text + COMPLETION_TOKENS_PER_CHAR * max(task_chars, 0)
    return min(ceiling, math.ceil(wanted))


def _free_text_tokens(schema: Mapping[str, Any]) -> float:
    """Tokens of the bounded strings a schema holds outside arrays (arrays scale with the task,
    which the per-character term covers); of alternatives, the largest."""
    total = 0.0
    if schema.get("type") == "string" and isinstance(schema.get("maxLength"), int):
        total += schema["maxLength"] / _FREE_TEXT_CHARS_PER_TOKEN
    properties = schema.get("properties")
    if isinstance(properties, Mapping):
        total += sum(_free_text_tokens(p) for p in properties.values() if isinstance(p, Mapping))
    for key in ("anyOf", "oneOf"):
        variants = schema.get(key)
        if isinstance(variants, list):
            total += max((_free_text_tokens(v) for v in variants if isinstance(v, Mapping)),
                         default=0.0)
    return total
