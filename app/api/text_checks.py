"""The checks every request body gets: text that no encoder can write (a lone UTF-16 surrogate)
or no database can store (a NUL), strict types, and how deeply a free-form value nests;
``Strict`` is the base of every request body."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ConfigDict, model_validator
from pydantic_core import PydanticCustomError

# Nesting a free-form observation may have. A scene graph is about five levels deep; JSON nested
# close to the parser's own limit (~1000) parses, but then overflows the stack where it is
# serialised again (the database's JSON column), which was a 500 instead of a 422.
MAX_OBSERVATION_DEPTH = 32


def shallow_observation(value: Any) -> Any:
    """Refuse an observation nesting deeper than ``MAX_OBSERVATION_DEPTH`` (plans and progress)."""
    if json_depth(value, MAX_OBSERVATION_DEPTH) > MAX_OBSERVATION_DEPTH:
        raise ValueError(f"the observation nests more than {MAX_OBSERVATION_DEPTH} levels")
    return value


def json_depth(value: Any, limit: int) -> int:
    """Return how deeply ``value`` nests lists and dicts, counting no further than ``limit + 1``
    (iterative, so a deep value cannot overflow the stack here either)."""
    deepest = 0
    stack: list[tuple[Any, int]] = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if not isinstance(item, dict | list):
            continue
        deepest = max(deepest, depth)
        if deepest > limit:
            return deepest
        children = item.values() if isinstance(item, dict) else item
        stack.extend((child, depth + 1) for child in children)
    return deepest


# A JSON "\ud800" escape (or CESU-8 bytes, which the JSON parser lets through) decodes to a lone
# UTF-16 surrogate: not a character, so no UTF-8 encoder (the databases', the planner files')
# can write it. A pair of escapes, high then low, decodes to one character and is fine. A NUL
# (U+0000) is a character, but PostgreSQL stores none in text or JSON: a 500 at the INSERT.
_INVALID = re.compile("[\x00\ud800-\udfff]")
INVALID_TEXT = "invalid_text"
"""The pydantic error type of such text; ``app.api.errors`` names where it is from its context."""

_Trail = tuple["_Trail", str | int] | None
"""The keys and indices from the body down to a value, innermost last (no copying per level)."""


@dataclass(frozen=True)
class InvalidText:
    """Where a request body holds text that cannot be stored: a lone UTF-16 surrogate (not valid
    UTF-8) or a NUL."""

    loc: tuple[str | int, ...]
    """Keys and list indices from the body down to the string (for a key: down to the key)."""
    in_key: bool
    code_point: int
    index: int
    """The character's position in its string."""

    @property
    def where(self) -> str:
        """The path as a client writes it, e.g. ``observation.objects[0].name``."""
        parts: list[str] = []
        for step in self.loc:
            if isinstance(step, int):
                parts.append(f"[{step}]")
            else:
                parts.append(("." if parts else "") + printable(step).replace("\x00", "\\u0000"))
        return "".join(parts) or "the body"

    @property
    def problem(self) -> str:
        if self.code_point == 0:
            what = "this key holds" if self.in_key else "the text holds"
            return (f"{what} a NUL character (U+0000) at character {self.index}, which cannot "
                    "be stored")
        what = "this key is" if self.in_key else "the text is"
        return (f"{what} not valid UTF-8: a lone UTF-16 surrogate U+{self.code_point:04X} at "
                f"character {self.index} (a surrogate is only valid as half of a pair, "
                "high then low)")


def printable(text: str) -> str:
    """``text`` with any lone surrogate written as its escape: safe to store and to encode."""
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


def _invalid_in(text: str) -> tuple[int, int] | None:
    # isascii is O(1) for Python's compact strings and the NUL scan is one memchr: the common
    # case costs next to nothing.
    if text.isascii() and "\x00" not in text:
        return None
    match = _INVALID.search(text)
    return None if match is None else (ord(match.group()), match.start())


def _unwind(trail: _Trail) -> tuple[str | int, ...]:
    steps: list[str | int] = []
    while trail is not None:
        trail, step = trail
        steps.append(step)
    return tuple(reversed(steps))


def _may_hold_invalid(value: Any) -> bool:
    """Whether ``value``'s strings or keys may hold a lone surrogate or a NUL: one pass in C
    over its JSON text, several times faster than the walk that says where."""
    try:
        text = json.dumps(value, ensure_ascii=False, default=lambda _: None)
    except RecursionError:  # nested too deeply to serialise from here: the walk is iterative
        return True
    except ValueError:  # a circular value, which no parsed body is: nothing to walk
        return False
    # A NUL is written as its escape (so is a backslash before "u0000": then the walk decides).
    return "\\u0000" in text or _invalid_in(text) is not None


def find_invalid_text(value: Any) -> InvalidText | None:
    """Return the first string or dict key found in ``value`` (parsed JSON) that is not valid
    UTF-8 or holds a NUL, or None when all of it can be stored. Iterative, like
    ``json_depth``."""
    if not _may_hold_invalid(value):
        return None
    stack: list[tuple[Any, _Trail]] = [(value, None)]
    while stack:
        item, trail = stack.pop()
        if isinstance(item, str):
            found = _invalid_in(item)
            if found is not None:
                return InvalidText(_unwind(trail), False, *found)
        elif isinstance(item, dict):
            for key in item:
                found = _invalid_in(key) if isinstance(key, str) else None
                if found is not None:
                    return InvalidText(_unwind((trail, key)), True, *found)
            stack.extend((child, (trail, key)) for key, child in reversed(item.items()))
        elif isinstance(item, list):
            stack.extend((child, (trail, i)) for i, child in reversed(list(enumerate(item))))
    return None


class Strict(BaseModel):
    """A request body: unknown fields refused, strict types (``true`` is no number, ``"5"``
    no integer), and no text in it that cannot be stored (not valid UTF-8, or a NUL)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    @model_validator(mode="before")
    @classmethod
    def _valid_text(cls, data: Any) -> Any:
        # The whole body as parsed, keys and free-form values (an observation) included:
        # such text fails wherever it goes next (the database, the planner, the LLM call).
        found = find_invalid_text(data)
        if found is not None:
            raise PydanticCustomError(INVALID_TEXT, "{where}: {problem}",
                                      {"where": found.where, "problem": found.problem,
                                       "path": found.loc})
        return data
