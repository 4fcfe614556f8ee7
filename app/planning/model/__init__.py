"""The planning core's vocabulary: errors, diagnostics, the extraction, safe names and the frozen
PDDL models with their parser. It imports no other part of the core."""

from app.planning.model.diagnostics import Diagnostic, Severity
from app.planning.model.errors import (
    DomainMismatchError,
    ExtractionFormatError,
    GoalNotConjunctiveError,
    PDDLParseError,
    PlannerUnavailableError,
    PlanningError,
    PlanSyntaxError,
    UnsupportedRequirementError,
)
from app.planning.model.extraction import Extraction, Fact, ObjectDecl
from app.planning.model.names import SAFE_NAME, SafeNamer, is_safe, make_safe, normalise, squash
from app.planning.model.pddl import (
    ActionSig,
    ArgTypes,
    Atom,
    DomainModel,
    Literal,
    ParsedTask,
    PredicateSig,
    ProblemModel,
    parse_domain,
    parse_task,
    problem_domain_name,
    rename_problem_domain,
)
from app.planning.model.text_cache import TextCache

__all__ = [
    "SAFE_NAME", "ActionSig", "ArgTypes", "Atom", "Diagnostic", "DomainMismatchError",
    "DomainModel", "Extraction", "ExtractionFormatError", "Fact", "GoalNotConjunctiveError",
    "Literal", "ObjectDecl", "PDDLParseError", "ParsedTask", "PlanSyntaxError",
    "PlannerUnavailableError", "PlanningError", "PredicateSig", "ProblemModel", "SafeNamer",
    "Severity", "TextCache", "UnsupportedRequirementError", "is_safe", "make_safe", "normalise",
    "parse_domain", "parse_task", "problem_domain_name", "rename_problem_domain", "squash",
]
