"""PDDL-safe identifiers: an extracted name can never inject PDDL text.

Names are rewritten, not rejected, where the rewrite is unambiguous; the caller keeps the mapping
(original → safe) so every rewrite is reported and can be undone when showing results.
"""

from __future__ import annotations

import re
import unicodedata

SAFE_NAME = re.compile(r"^[a-z][a-z0-9_-]*$")
MAX_NAME_LEN = 64

# Words with a meaning in PDDL syntax; an object named so would change how the text parses.
RESERVED = frozenset(
    {
        "and", "or", "not", "imply", "either", "forall", "exists", "when", "object", "define",
        "domain", "problem", "increase", "decrease", "assign", "minimize", "maximize",
        "total-cost", "number", "at", "over", "start", "end", "all",
    }
)


def is_safe(name: str) -> bool:
    """Tell whether ``name`` can stand in PDDL text as it is."""
    return bool(SAFE_NAME.match(name)) and len(name) <= MAX_NAME_LEN and name not in RESERVED


def normalise(name: str) -> str:
    """Case and whitespace normalisation only: what a person would call the same name."""
    # ``str.split()`` cuts at exactly the characters ``\s`` matches (both are str.isspace), at a
    # sixth of ``re.sub``'s cost (timeit): a check and its grounding normalise ~125 names a task.
    return "_".join(name.split()).lower()


def squash(name: str) -> str:
    """Lower-case ``name`` and drop its spaces, ``_`` and ``-``: the key under which spellings
    that differ only in separators meet ("at-robby", "At_Robby", "atrobby")."""
    return "".join(name.lower().replace("_", "").replace("-", "").split())


def make_safe(name: str) -> str:
    """Rewrite ``name`` into a PDDL-safe identifier (deterministic; may collide, see ``SafeNamer``)."""
    text = unicodedata.normalize("NFKD", normalise(name)).encode("ascii", "ignore").decode()
    text = re.sub(r"[^a-z0-9_-]+", "_", text).strip("_-")
    text = re.sub(r"_+", "_", text)
    if not text:
        text = "obj"
    if not text[0].isalpha():
        text = "o_" + text
    if text in RESERVED:
        text = "x_" + text
    return text[:MAX_NAME_LEN].rstrip("_-") or "obj"


class SafeNamer:
    """Maps original names to distinct safe names, first come first served.

    Mutable by design but short-lived: one instance per checked extraction.
    """

    def __init__(self, reserved: set[str] | None = None) -> None:
        self._taken: set[str] = set(reserved or ())
        self.mapping: dict[str, str] = {}

    def reserve(self, originals: list[str]) -> None:
        """Claim names that are already safe first, so a rewrite never steals a real name."""
        for original in originals:
            key = normalise(original)
            if is_safe(key) and key not in self.mapping:
                self._taken.add(key)
                self.mapping[key] = key

    def name(self, original: str) -> str:
        """Return the safe name for ``original`` (names equal up to case/space share one)."""
        key = normalise(original)
        if key in self.mapping:
            return self.mapping[key]
        base = make_safe(key)
        candidate, n = base, 2
        while candidate in self._taken:
            candidate = f"{base[: MAX_NAME_LEN - 4]}_{n}"
            n += 1
        self._taken.add(candidate)
        self.mapping[key] = candidate
        return candidate
