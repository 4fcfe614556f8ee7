"""A plan checked against its parsed task step by step, with VAL's semantics (``validator``)."""

from app.planning.model.plan_text import PlanStep, parse_plan
from app.planning.validate.validator import (
    Execution,
    ValidationResult,
    execute_plan,
    validate_plan,
    validate_texts,
)

__all__ = [
    "Execution", "PlanStep", "ValidationResult", "execute_plan", "parse_plan", "validate_plan",
    "validate_texts",
]
