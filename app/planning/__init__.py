"""The planning core: pure and synchronous, no web, database or queue (tests/planning/test_layering.py).

Its public face, what the rest of the service uses: a domain (``domains``), a task text read by
rules (``rules``) or an observation (``observe``) into an ``Extraction`` (``model``), checked
(Level 1, ``check``) and grounded in its text (Level 2, ``grounding``), written as problem PDDL
(``mapper``), solved by Fast Downward (``downward``), its plan validated (``validate``) and said
in words (``render``), or its unsolvability explained (``diagnose``). Each subpackage's own
face has the rest; modules inside the core import modules or subpackage faces, never this one.
"""

from app.planning.check import CheckResult, check_extraction
from app.planning.corroborate import (
    Corroboration,
    SecondReading,
    compare,
    confirms_goal,
    copied_example,
    cross_validate,
    example_similarity,
    readings_disagree,
    second_reading,
)
from app.planning.diagnose import diagnose_unsolved, outcome_diagnostics
from app.planning.domains import DomainLibrary, DomainSpec, load_library
from app.planning.downward import Outcome, SolveResult, SolverLimits, solve, solve_with
from app.planning.grounding import TaskSource, ground_extraction, with_text_names
from app.planning.mapper import to_problem_pddl
from app.planning.model import Diagnostic, Extraction, PlanningError, Severity
from app.planning.observe import is_scene_graph, scene_graph_facts
from app.planning.problem import PreparedProblem, UnknownDomainError, prepare
from app.planning.render import say_failure, say_plan, say_unmet_goals
from app.planning.rules import RulesResult, extract_with_rules
from app.planning.validate import ValidationResult, validate_texts

__all__ = [
    "CheckResult", "Corroboration", "Diagnostic", "DomainLibrary", "DomainSpec", "Extraction",
    "Outcome", "PlanningError", "PreparedProblem", "RulesResult", "SecondReading", "Severity",
    "SolveResult", "SolverLimits", "TaskSource", "UnknownDomainError", "ValidationResult",
    "check_extraction", "compare", "confirms_goal", "copied_example", "cross_validate",
    "diagnose_unsolved", "example_similarity", "extract_with_rules", "ground_extraction",
    "is_scene_graph", "load_library", "outcome_diagnostics", "prepare", "readings_disagree",
    "say_failure", "say_plan", "say_unmet_goals", "scene_graph_facts", "second_reading", "solve",
    "solve_with", "to_problem_pddl", "validate_texts", "with_text_names",
]
