"""The closed sets the pipeline reports and the database stores (as these very strings)."""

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
    LLM_TIMEOUT = "llm_timeout"
    """The model gave no answer in time; the message names the wait and the setting to raise
    (``DUPLEX_LLM_TIMEOUT_S``, ``DUPLEX_FAST_BUDGET_S``)."""
    INVALID_EXTRACTION = "invalid_extraction"
    """Level 1 left errors (unknown predicates, untyped objects, empty goal...)."""
    UNGROUNDED_EXTRACTION = "ungrounded_extraction"
    """The extraction is not about the task: objects the text does not name, names it misses."""
    GOAL_ALREADY_TRUE = "goal_already_true"
    """A model's goal holds in its initial state and no second reading confirmed it."""
    COPIED_EXAMPLE = "copied_example"
    """A model answered the worked example's facts for a task that is not the example."""
    READINGS_DISAGREE = "readings_disagree"
    """The plan does not hold on a second, complete reading of the task text."""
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
    UNKNOWN_DOMAIN = "unknown_domain"
    """The job's domain was deleted before the slow system could work on it."""


class RoundKind(StrEnum):
    """What kind of round an attempt was; the slow system tries its kinds in this order."""

    FAST = "fast"
    """The fast system's one attempt (round 0)."""
    REPLAN = "replan"
    """The same problem with the slow system's planner budget (the fast one ran out of time)."""
    DETERMINISTIC_REPAIR = "deterministic_repair"
    """No LLM: the Level-1-checked extraction, with the facts Level 1 could not fix dropped."""
    LLM_REPAIR = "llm_repair"
    """The slow model revises the extraction from the diagnostics."""
    EXECUTION_REPLAN = "execution_replan"
    """A plan from the state a robot observed while executing (``POST /v1/jobs/{id}/progress``)."""
    PLAN_IMPROVEMENT = "plan_improvement"
    """A search for a cheaper plan of a succeeded job's problem, after its first plan
    (``app.pipeline.improve``); never a repair round."""


class ExecutionState(StrEnum):
    """What a job's last execution report made of its plan (the progress record's ``outcome``)."""

    ON_PLAN = "on_plan"
    """The world is as the plan expects: nothing changed."""
    REPLANNED = "replanned"
    """A plan from the observed state replaced the job's plan."""
    REPLAN_FAILED = "replan_failed"
    """No plan from the observed state: the job keeps its last good plan, which no longer fits."""


class Extractor(StrEnum):
    """Where an attempt's extraction came from."""

    RULES = "rules"
    """The offline rule-based extractor."""
    LLM = "llm"
    """The fast model (round 0) or the slow model (an ``llm_repair`` round)."""
    ORACLE = "oracle"
    """A benchmark's ground-truth facts."""
    OBSERVATION = "observation"
    """Structured observation facts, with no text to read."""
    STORED = "stored"
    """The last attempt's extraction, planned again (``replan``)."""
    REPAIR = "repair"
    """The last attempt's extraction as Level 1 left it (``deterministic_repair``)."""
