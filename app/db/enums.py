"""The closed sets of values stored in the database (each also guarded by a CHECK constraint)."""

from __future__ import annotations

from enum import StrEnum

from app.outcomes import Extractor, FailureReason, RoundKind, System

__all__ = ["FINAL_STATUSES", "AttemptOutcome", "Extractor", "FailureReason", "JobStatus",
           "RoundKind", "System", "check_in"]


class JobStatus(StrEnum):
    QUEUED = "queued"
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    CANCELLED = "cancelled"

    @property
    def is_final(self) -> bool:
        """True for the states a job never leaves."""
        return self in FINAL_STATUSES


FINAL_STATUSES = frozenset({JobStatus.SUCCEEDED, JobStatus.FAILED, JobStatus.CANCELLED})


class AttemptOutcome(StrEnum):
    SUCCEEDED = "succeeded"
    FAILED = "failed"


def check_in(column: str, enum_cls: type[StrEnum]) -> str:
    """Return the SQL of a CHECK constraint limiting ``column`` to ``enum_cls``'s values."""
    values = ", ".join(f"'{member.value}'" for member in enum_cls)
    return f"{column} IN ({values})"
