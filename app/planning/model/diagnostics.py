"""Diagnostics: machine-readable findings about an extraction, a problem, or a failed solve.

Every layer (Level 1 checks, Level 2 semantic checks, Level 3 planner diagnostics, the validator)
reports in this one shape, so the service stores them alike and the repair prompt renders them.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Any


class Severity(StrEnum):
    INFO = "info"
    """A fix was applied and the result is unambiguous (e.g. a name lower-cased)."""
    WARNING = "warning"
    """Something was dropped or guessed; the plan may still be right."""
    ERROR = "error"
    """The problem cannot be solved as extracted; the slow system must repair it."""


@dataclass(frozen=True)
class Diagnostic:
    """One finding of a check about an extraction, a problem or a plan: its level, a stable
    ``code``, a message for people, and what it is about; stored with the attempt and shown to
    the slow model."""

    level: int
    """1: Level-1 check, 2: semantic check, 3: planner/reachability, 0: validator or service."""
    code: str
    message: str
    severity: Severity = Severity.ERROR
    subject: tuple[str, ...] = ()
    """The facts, atoms or objects concerned, in PDDL notation (``(on b1 b2)``, ``b1``)."""
    suggest: tuple[str, ...] = ()
    """Ground facts whose addition to the initial state would remove the cause; never applied
    without the slow model (JSON ``"suggest": [{"add": "(clean shot2)"}]``, only when any)."""

    def to_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "level": self.level,
            "code": self.code,
            "severity": str(self.severity),
            "message": self.message,
            "subject": list(self.subject),
        }
        if self.suggest:
            data["suggest"] = [{"add": fact} for fact in self.suggest]
        return data

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Diagnostic:
        return cls(
            level=int(data["level"]),
            code=str(data["code"]),
            message=str(data["message"]),
            severity=Severity(data.get("severity", "error")),
            subject=tuple(str(s) for s in data.get("subject", ())),
            suggest=tuple(str(s["add"]) for s in data.get("suggest", ())),
        )
