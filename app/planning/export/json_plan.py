"""The structured plan as JSON, and the JSON Schema of that shape (for the API's docs).

Version 1 of the shape. A fact is ``{"predicate": "on", "args": ["b1", "b2"]}``; the state after
step k is ``initial_state`` with each step's ``state_change`` applied in turn (remove, then add).
"""

from __future__ import annotations

from typing import Any

from app.planning.domains.glossary import Picture
from app.planning.export.preconditions import CompoundCondition, Condition
from app.planning.export.structured import StructuredPlan, StructuredStep
from app.planning.model.pddl import Atom

FORMAT = "duplex.structured-plan"
VERSION = 1


def _fact(atom: Atom) -> dict[str, Any]:
    return {"predicate": atom.predicate, "args": list(atom.args)}


def _facts(atoms: tuple[Atom, ...]) -> list[dict[str, Any]]:
    return [_fact(a) for a in atoms]


def _condition(condition: Condition) -> dict[str, Any]:
    if isinstance(condition, CompoundCondition):
        return {"kind": "compound", "pddl": condition.pddl}
    return {
        "kind": "literal",
        "pddl": str(condition),
        "predicate": condition.atom.predicate,
        "args": list(condition.atom.args),
        "negated": condition.negated,
    }


def _step(step: StructuredStep) -> dict[str, Any]:
    return {
        "number": step.number,
        "action": step.action,
        "pddl": step.pddl,
        "arguments": [
            {
                "parameter": a.parameter,
                "value": a.value,
                "type": a.type,
                "parameter_types": list(a.parameter_types),
            }
            for a in step.arguments
        ],
        "preconditions": [_condition(c) for c in step.preconditions],
        "effects": {"add": _facts(step.adds), "delete": _facts(step.deletes)},
        "cost": step.cost,
        "state_change": {"added": _facts(step.added), "removed": _facts(step.removed)},
        "text": step.text,
    }


def to_json(plan: StructuredPlan) -> dict[str, Any]:
    """Return the plan as plain JSON data in the shape ``PLAN_JSON_SCHEMA`` describes."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "domain": plan.domain,
        "problem": plan.problem,
        "cost": plan.cost,
        "unit_cost": plan.unit_cost,
        "objects": [{"name": name, "type": type_name} for name, type_name in plan.objects],
        "picture": plan.picture.value,
        "initial_state": _facts(plan.initial_state),
        "steps": [_step(s) for s in plan.steps],
    }


def _array(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


def _object(properties: dict[str, Any], description: str) -> dict[str, Any]:
    return {
        "type": "object",
        "description": description,
        "properties": properties,
        "required": list(properties),
        "additionalProperties": False,
    }


_NAMES = _array({"type": "string"})
_FACT: dict[str, Any] = {"$ref": "#/$defs/fact"}

PLAN_JSON_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "StructuredPlan",
    "$defs": {
        "fact": _object(
            {"predicate": {"type": "string"}, "args": _NAMES},
            "A ground atom: (on b1 b2) is {predicate: on, args: [b1, b2]}.",
        ),
        "condition": {
            "description": "One conjunct of a step's ground precondition.",
            "oneOf": [
                _object(
                    {
                        "kind": {"const": "literal"},
                        "pddl": {"type": "string"},
                        "predicate": {"type": "string", "description": "'=' for an equality"},
                        "args": _NAMES,
                        "negated": {"type": "boolean"},
                    },
                    "A literal, e.g. (not (on b1 b2)).",
                ),
                _object(
                    {"kind": {"const": "compound"}, "pddl": {"type": "string"}},
                    "An or / forall / exists condition, kept in PDDL.",
                ),
            ],
        },
        "argument": _object(
            {
                "parameter": {"type": "string", "description": "The PDDL parameter, ?ob"},
                "value": {"type": "string", "description": "The object passed"},
                "type": {"type": "string", "description": "The object's declared type"},
                "parameter_types": _NAMES,
            },
            "One argument of a step.",
        ),
        "step": _object(
            {
                "number": {"type": "integer", "minimum": 1},
                "action": {"type": "string"},
                "pddl": {"type": "string", "description": "The step as in a plan file"},
                "arguments": _array({"$ref": "#/$defs/argument"}),
                "preconditions": _array({"$ref": "#/$defs/condition"}),
                "effects": _object(
                    {"add": _array(_FACT), "delete": _array(_FACT)},
                    "The effects applied (conditional ones: those whose condition held).",
                ),
                "cost": {"type": "integer", "minimum": 0},
                "state_change": _object(
                    {"added": _array(_FACT), "removed": _array(_FACT)},
                    "How the state after the step differs from the state before it.",
                ),
                "text": {"type": ["string", "null"], "description": "The step in plain words"},
            },
            "One step of the plan.",
        ),
    },
    **_object(
        {
            "format": {"const": FORMAT},
            "version": {"const": VERSION},
            "domain": {"type": "string"},
            "problem": {"type": "string"},
            "cost": {"type": "integer", "minimum": 0},
            "unit_cost": {"type": "boolean"},
            "objects": _array(_object(
                {"name": {"type": "string"}, "type": {"type": "string"}},
                "An object of the task (the domain's constants first) and its declared type.")),
            "picture": {"enum": [p.value for p in Picture],
                        "description": "How a state is drawn (the domain's picture:)"},
            "initial_state": _array(_FACT),
            "steps": _array({"$ref": "#/$defs/step"}),
        },
        "A validated plan, step by step, with the states it goes through.",
    ),
}
"""The JSON Schema (draft 2020-12) of ``to_json``'s output, pydantic-free."""
