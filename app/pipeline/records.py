"""What one attempt produced, step by step: the unit the service stores and shows."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from types import MappingProxyType
from typing import Any

from app.llm.client import LLMCallRecord
from app.outcomes import Extractor, FailureReason, RoundKind, System
from app.planning import Diagnostic, Extraction, SolveResult, ValidationResult
from app.planning.corroborate import Corroboration

__all__ = ["Attempt", "Extractor", "FailureReason", "RoundKind", "System"]


@dataclass(frozen=True)
class Attempt:
    system: System
    round: int
    kind: RoundKind
    extractor: Extractor
    model: str | None = None
    llm_calls: tuple[LLMCallRecord, ...] = ()
    raw_extraction: Any = None
    extraction: Extraction | None = None
    problem_pddl: str | None = None
    solve: SolveResult | None = None
    validation: ValidationResult | None = None
    diagnostics: tuple[Diagnostic, ...] = ()
    failure_reason: FailureReason | None = None
    failure_message: str = ""
    plan: tuple[str, ...] = ()
    plan_words: tuple[str, ...] = ()
    timings: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    corroboration: Corroboration | None = None
    """A model's extraction held against the offline reader's (None: no second reading ran)."""
    started_at: datetime | None = None
    """When the attempt began, before its extraction (None: taken as when it finished)."""
    finished_at: datetime | None = None
    """When it ended (None: taken as when it is stored)."""

    @property
    def succeeded(self) -> bool:
        return self.failure_reason is None and self.validation is not None and self.validation.valid

    def summary(self) -> dict[str, Any]:
        """A JSON-able summary (what the CLI prints with --json)."""
        return {
            "system": str(self.system),
            "round": self.round,
            "kind": str(self.kind),
            "extractor": str(self.extractor),
            "model": self.model,
            "succeeded": self.succeeded,
            "failure_reason": str(self.failure_reason) if self.failure_reason else None,
            "failure_message": self.failure_message,
            "extraction": self.extraction.to_json() if self.extraction else None,
            "problem_pddl": self.problem_pddl,
            "planner": None if self.solve is None else {
                "outcome": str(self.solve.outcome), "config": self.solve.config,
                "planner_time_s": round(self.solve.planner_time_s, 4),
                "message": self.solve.message, "cost": self.solve.cost,
            },
            "validation": None if self.validation is None else self.validation.to_json(),
            "plan": list(self.plan),
            "plan_words": list(self.plan_words),
            "diagnostics": [d.to_json() for d in self.diagnostics],
            "llm_calls": [c.to_json() for c in self.llm_calls],
            "timings": {k: round(v, 4) for k, v in self.timings.items()},
            "corroboration": None if self.corroboration is None else self.corroboration.to_json(),
        }


def now() -> datetime:
    """The wall clock an attempt's ``started_at`` and ``finished_at`` are read on (aware UTC)."""
    return datetime.now(UTC)


def ended(attempt: Attempt) -> Attempt:
    """The attempt, finished now."""
    return replace(attempt, finished_at=now())
