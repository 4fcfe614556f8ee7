"""The closed sets of outcomes the pipeline reports and the database stores."""

from __future__ import annotations

from enum import StrEnum


class System(StrEnum):
    """Which half of DUPLEX produced an attempt (or solved a job)."""

    FAST = "fast"
    SLOW = "slow"


class FailureReason(StrEnum):
    """Typed reasons a job or an attempt failed."""

    EXTRACTION_ERROR = "extraction_error"
    """No extraction could be had (LLM unreachable, answer not JSON, rules found nothing)."""
    INVALID_EXTRACTION = "invalid_extraction"
    """Level 1 left errors (unknown predicates, untyped objects, empty goal...)."""
    UNGROUNDED_EXTRACTION = "ungrounded_extraction"
    """The extraction is not about the task: objects the text does not name, names it misses."""
    GOAL_ALREADY_TRUE = "goal_already_true"
    """A model's goal holds in its initial state: the slow system must confirm it first."""
    UNSOLVABLE = "unsolvable"
    PLANNER_TIMEOUT = "planner_timeout"
    PLANNER_MEMOUT = "planner_memout"
    PLANNER_ERROR = "planner_error"
    INVALID_PLAN = "invalid_plan"
    CANCELLED = "cancelled"
    SLOW_MODEL_REQUIRED = "slow_model_required"
    NO_PROGRESS = "no_progress"
    ROUNDS_EXHAUSTED = "rounds_exhausted"
    SLOW_LLM_ERROR = "slow_llm_error"
    INTERNAL_ERROR = "internal_error"
    """The service's own fault: handling the job crashed ``DUPLEX_MAX_JOB_CRASHES`` times."""
