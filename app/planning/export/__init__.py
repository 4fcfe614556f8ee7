"""Plans a robot backend can execute: the validated plan step by step, and its export formats.

``structured_plan`` steps a plan with the validator and keeps everything it saw; ``to_json``,
``to_pddl_plan`` and ``to_behavior_tree`` write it as JSON (``PLAN_JSON_SCHEMA``), an IPC plan
file, and BehaviorTree.CPP v4 XML; ``formats`` names them (``export`` writes one).
"""

from app.planning.export.behavior_tree import BehaviorTreeExportError, port_names, to_behavior_tree
from app.planning.export.formats import (
    DEFAULT_FORMAT,
    PlanFormat,
    UnknownPlanFormatError,
    export,
    parse_format,
)
from app.planning.export.json_plan import PLAN_JSON_SCHEMA, to_json
from app.planning.export.pddl_plan import to_pddl_plan
from app.planning.export.preconditions import CompoundCondition, Condition, split_precondition
from app.planning.export.structured import (
    Argument,
    InvalidPlanError,
    StructuredPlan,
    StructuredStep,
    structured_plan,
)

__all__ = [
    "DEFAULT_FORMAT",
    "PLAN_JSON_SCHEMA",
    "Argument",
    "BehaviorTreeExportError",
    "CompoundCondition",
    "Condition",
    "InvalidPlanError",
    "PlanFormat",
    "StructuredPlan",
    "StructuredStep",
    "UnknownPlanFormatError",
    "export",
    "parse_format",
    "port_names",
    "split_precondition",
    "structured_plan",
    "to_behavior_tree",
    "to_json",
    "to_pddl_plan",
]
