"""The closed sets of values stored in the database (each also guarded by a CHECK constraint)."""

from __future__ import annotations

from enum import StrEnum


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


class System(StrEnum):
    """Which half of DUPLEX produced an attempt (or solved a job)."""

    FAST = "fast"
    SLOW = "slow"


class AttemptOutcome(StrEnum):
    SUCCEEDED = "succeeded"
    FAILED = "failed"


class FailureReason(StrEnum):
    """Typed reasons a job or an attempt failed (stored as plain strings, so the pipeline may
    record a reason not listed here without a migration)."""

    EXTRACTION_ERROR = "extraction_error"
    INVALID_EXTRACTION = "invalid_extraction"
    UNSOLVABLE = "unsolvable"
    PLANNER_TIMEOUT = "planner_timeout"
    INVALID_PLAN = "invalid_plan"
    SLOW_MODEL_REQUIRED = "slow_model_required"
    NO_PROGRESS = "no_progress"
    ROUNDS_EXHAUSTED = "rounds_exhausted"
    SLOW_LLM_ERROR = "slow_llm_error"
    CANCELLED = "cancelled"


def check_in(column: str, enum_cls: type[StrEnum]) -> str:
    """Return the SQL of a CHECK constraint limiting ``column`` to ``enum_cls``'s values."""
    values = ", ".join(f"'{member.value}'" for member in enum_cls)
    return f"{column} IN ({values})"
