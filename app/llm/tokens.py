"""A tokenizer-free token estimate, for prompt-size reporting only.

Real BPE tokenizers give about four characters a token in English prose but nearly one token a
punctuation mark in JSON, so neither a character count nor a word count alone is close on both.
The mean of the two is within ~20 % of cl100k on both kinds of text, which is enough to report
prompt sizes; billing numbers come from the server's ``usage``.
"""

from __future__ import annotations

import re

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
