"""Request and response bodies of the HTTP API (pydantic, at the edge only)."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, HttpUrl, field_validator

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


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class PlanOptions(Strict):
    wait: float = Field(default=0.0, ge=0, le=600,
                        description="seconds to wait for the slow system (capped by the server)")
    time_limit: float | None = Field(default=None, gt=0, le=600,
                                     description="fast-path planner seconds (capped)")
    webhook_url: HttpUrl | None = Field(default=None, description="notified when the job ends")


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
