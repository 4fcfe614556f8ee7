"""Request and response bodies of the HTTP API (pydantic, at the edge only)."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, HttpUrl, field_validator, model_validator
from pydantic_core import PydanticCustomError

from app.config import environment_webhook_policy
from app.webhooks.address import url_refusal

MAX_PDDL = 1_000_000
# Nesting a free-form observation may have. A scene graph is about five levels deep; JSON nested
# close to the parser's own limit (~1000) parses, but then overflows the stack where it is
# serialised again (the database's JSON column), which was a 500 instead of a 422.
MAX_OBSERVATION_DEPTH = 32


def has_nul(value: Any) -> bool:
    """Tell whether a NUL character (U+0000) is anywhere in ``value``'s strings or keys.

    PostgreSQL cannot store one in text or JSON: refused here with a 422 rather than failing
    the INSERT with a 500. Iterative, like ``json_depth``."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            if "\x00" in item:
                return True
        elif isinstance(item, dict):
            stack.extend(item.keys())
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return False


def _no_nul(value: Any) -> Any:
    if has_nul(value):
        raise ValueError("NUL characters (U+0000) are not accepted")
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
# can write it. A pair of escapes, high then low, decodes to one character and is fine.
_SURROGATE = re.compile("[\ud800-\udfff]")
INVALID_TEXT = "invalid_text"
"""The pydantic error type of such text; ``app.api.errors`` names where it is from its context."""

_Trail = tuple["_Trail", str | int] | None
"""The keys and indices from the body down to a value, innermost last (no copying per level)."""


@dataclass(frozen=True)
class InvalidText:
    """Where a request body holds text that is not valid UTF-8: a lone UTF-16 surrogate."""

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
                parts.append(("." if parts else "") + printable(step))
        return "".join(parts) or "the body"

    @property
    def problem(self) -> str:
        what = "this key is" if self.in_key else "the text is"
        return (f"{what} not valid UTF-8: a lone UTF-16 surrogate U+{self.code_point:04X} at "
                f"character {self.index} (a surrogate is only valid as half of a pair, "
                "high then low)")


def printable(text: str) -> str:
    """``text`` with any lone surrogate written as its escape: safe to store and to encode."""
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


def _surrogate_in(text: str) -> tuple[int, int] | None:
    if text.isascii():  # O(1) for Python's compact strings: the common case costs nothing
        return None
    match = _SURROGATE.search(text)
    return None if match is None else (ord(match.group()), match.start())


def _unwind(trail: _Trail) -> tuple[str | int, ...]:
    steps: list[str | int] = []
    while trail is not None:
        trail, step = trail
        steps.append(step)
    return tuple(reversed(steps))


def _may_hold_surrogate(value: Any) -> bool:
    """Whether ``value``'s strings or keys may hold a lone surrogate: one pass in C over its
    JSON text, several times faster than the walk that says where."""
    try:
        text = json.dumps(value, ensure_ascii=False, default=lambda _: None)
    except RecursionError:  # nested too deeply to serialise from here: the walk is iterative
        return True
    except ValueError:  # a circular value, which no parsed body is: nothing to walk
        return False
    return _surrogate_in(text) is not None


def find_invalid_text(value: Any) -> InvalidText | None:
    """Return the first string or dict key found in ``value`` (parsed JSON) that is not valid
    UTF-8, or None when all of it is. Iterative, like ``json_depth``."""
    if not _may_hold_surrogate(value):
        return None
    stack: list[tuple[Any, _Trail]] = [(value, None)]
    while stack:
        item, trail = stack.pop()
        if isinstance(item, str):
            found = _surrogate_in(item)
            if found is not None:
                return InvalidText(_unwind(trail), False, *found)
        elif isinstance(item, dict):
            for key in item:
                found = _surrogate_in(key) if isinstance(key, str) else None
                if found is not None:
                    return InvalidText(_unwind((trail, key)), True, *found)
            stack.extend((child, (trail, key)) for key, child in reversed(item.items()))
        elif isinstance(item, list):
            stack.extend((child, (trail, i)) for i, child in reversed(list(enumerate(item))))
    return None


class Strict(BaseModel):
    """A request body: unknown fields refused, and no text in it that is not valid UTF-8."""

    model_config = ConfigDict(extra="forbid")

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


class PlanOptions(Strict):
    wait: float = Field(default=0.0, ge=0, le=600,
                        description="seconds to wait for the slow system (capped by the server)")
    time_limit: float | None = Field(default=None, gt=0, le=600,
                                     description="fast-path planner seconds (capped)")
    webhook_url: HttpUrl | None = Field(
        default=None, description="notified when the job ends; a public http(s) address "
        "without credentials (the server may allow private ones)")

    @field_validator("webhook_url")
    @classmethod
    def _deliverable(cls, value: HttpUrl | None) -> HttpUrl | None:
        # What the URL alone decides (a literal address, credentials) is refused now; a host
        # name is checked when it is resolved, at delivery.
        reason = None if value is None else url_refusal(str(value), environment_webhook_policy())
        if reason is not None:
            raise ValueError(reason)
        return value


class PlanRequest(Strict):
    domain: str = Field(min_length=1, max_length=64, pattern=r"^[a-z][a-z0-9_-]*$")
    task: str = Field(min_length=1, description="the task in plain language")
    observation: str | dict[str, Any] | None = Field(
        default=None, description="text, extraction-format facts, or a scene graph "
        f"(at most {MAX_OBSERVATION_DEPTH} levels of nesting)")
    options: PlanOptions = Field(default_factory=PlanOptions)

    @field_validator("observation")
    @classmethod
    def _shallow(cls, value: str | dict[str, Any] | None) -> str | dict[str, Any] | None:
        if json_depth(value, MAX_OBSERVATION_DEPTH) > MAX_OBSERVATION_DEPTH:
            raise ValueError(f"the observation nests more than {MAX_OBSERVATION_DEPTH} levels")
        return value

    # The task and the observation are stored with the job.
    _storable = field_validator("task", "observation")(_no_nul)


class SolveRequest(Strict):
    domain: str | None = Field(default=None, max_length=64)
    domain_pddl: str | None = Field(default=None, max_length=MAX_PDDL)
    problem_pddl: str = Field(min_length=1, max_length=MAX_PDDL)
    config: str | None = Field(default=None, max_length=64)
    time_limit: float | None = Field(default=None, gt=0, le=600)

    # The domain id is looked up in the database.
    _storable = field_validator("domain")(_no_nul)


class SolveResponse(BaseModel):
    status: str
    plan: list[str]
    plan_words: list[str] | None = None
    cost: int | None
    config: str
    planner_time_s: float
    message: str
    diagnostics: list[dict[str, Any]]


class ValidateRequest(Strict):
    domain: str | None = Field(default=None, max_length=64)
    domain_pddl: str | None = Field(default=None, max_length=MAX_PDDL)
    problem_pddl: str = Field(min_length=1, max_length=MAX_PDDL)
    plan: list[str] | str = Field(description="steps like '(pick-up b1)' or sas_plan text")

    # The domain id is looked up in the database.
    _storable = field_validator("domain")(_no_nul)


class ValidateResponse(BaseModel):
    valid: bool
    failed_step: int | None
    reason: str
    unsatisfied: list[str]
    unmet_goals: list[str]
    cost: int | None
    steps: int
    explanation: str | None = None
    diagnostics: list[dict[str, Any]] = []


class DomainSummary(BaseModel):
    id: str
    title: str
    description: str
    planner_config: str
    builtin: bool


class DomainDetail(DomainSummary):
    types: dict[str, Any]
    predicates: dict[str, Any]
    actions: dict[str, Any]
    constants: dict[str, str]
    extraction_schema: dict[str, Any]
    example: dict[str, Any]
    pddl: str


class DomainCreate(Strict):
    pddl: str = Field(min_length=1, max_length=MAX_PDDL)
    yaml: str = Field(min_length=1, max_length=500_000,
                      description="domain.yaml: id, title, glossary, planner, example")
    public: bool = Field(default=False, description="visible to every tenant")

    # Both texts are stored with the domain.
    _storable = field_validator("pddl", "yaml")(_no_nul)
