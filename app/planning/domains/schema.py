"""The extraction's JSON Schema for one domain, and a compact text rendering for prompts.

The schema bounds every list (``maxItems``) so that a constrained decoder cannot loop forever,
and enumerates the domain's types and predicates with their arities.
"""

from __future__ import annotations

from typing import Any

from app.planning.domains.glossary import Glossary, fill
from app.planning.model.names import SAFE_NAME
from app.planning.model.pddl import DomainModel

MAX_SCHEMA_OBJECTS = 300
MAX_SCHEMA_FACTS = 1500
NAME_MAX_LENGTH = 64


def _fact_schema(model: DomainModel, *, allow_negated: bool) -> dict[str, Any]:
    variants: list[dict[str, Any]] = []
    # A derived predicate is computed in every state: a goal may ask for it, no init sets it.
    names = model.predicates if allow_negated else set(model.predicates) - set(model.derived)
    for name in sorted(names):
        arity = model.predicates[name].arity
        properties: dict[str, Any] = {
            "predicate": {"type": "string", "const": name},
            "args": {
                "type": "array",
                "items": {"type": "string", "maxLength": NAME_MAX_LENGTH},
                "minItems": arity,
                "maxItems": arity,
            },
        }
        if allow_negated:
            properties["negated"] = {"type": "boolean"}
        variants.append(
            {
                "type": "object",
                "properties": properties,
                "required": ["predicate", "args"],
                "additionalProperties": False,
            }
        )
    return {"anyOf": variants}


def extraction_schema(model: DomainModel) -> dict[str, Any]:
    """Return the JSON Schema (draft 2020-12) of an extraction for ``model``."""
    types = sorted(t for t in model.types if t != "object") or ["object"]
    schema: dict[str, Any] = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": f"Extraction for domain {model.name}",
        "type": "object",
        "properties": {
            "objects": {
                "type": "array",
                "maxItems": MAX_SCHEMA_OBJECTS,
                "items": {
                    "type": "object",
                    "properties": {
                        "name": {
                            "type": "string",
                            "pattern": SAFE_NAME.pattern,
                            "maxLength": NAME_MAX_LENGTH,
                        },
                        "type": {"type": "string", "enum": types},
                    },
                    "required": ["name", "type"],
                    "additionalProperties": False,
                },
            },
            "init": {
                "type": "array",
                "maxItems": MAX_SCHEMA_FACTS,
                "items": _fact_schema(model, allow_negated=False),
            },
            "goal": {
                "type": "array",
                "maxItems": MAX_SCHEMA_FACTS,
                "items": _fact_schema(model, allow_negated=True),
            },
        },
        "required": ["objects", "init", "goal"],
        "additionalProperties": False,
    }
    if model.function_sigs:
        # Only where the domain has numeric functions: every other schema stays as it was.
        schema["properties"]["numbers"] = {"type": "array", "maxItems": MAX_SCHEMA_FACTS,
                                           "items": _number_schema(model)}
        schema["required"].append("numbers")
    return schema


def _arg_list(model: DomainModel, name: str) -> str:
    sig = model.predicates[name]
    return ", ".join("|".join(t) for t in sig.arg_types)


def _number_schema(model: DomainModel) -> dict[str, Any]:
    variants: list[dict[str, Any]] = []
    for name in sorted(model.function_sigs):
        arity = model.function_sigs[name].arity
        variants.append({
            "type": "object",
            "properties": {
                "function": {"type": "string", "const": name},
                "args": {"type": "array", "items": {"type": "string",
                                                    "maxLength": NAME_MAX_LENGTH},
                         "minItems": arity, "maxItems": arity},
                "value": {"type": "integer", "minimum": 0},
            },
            "required": ["function", "args", "value"],
            "additionalProperties": False,
        })
    return {"anyOf": variants}


def schema_text(model: DomainModel, glossary: Glossary | None = None) -> str:
    """Render the domain's vocabulary compactly: one line per type, constant and predicate."""
    lines: list[str] = []
    types = sorted(t for t in model.types if t != "object")
    if types:
        lines.append("Types:")
        for t in types:
            parent = model.types.get(t)
            meaning = glossary.types[t].meaning if glossary and t in glossary.types else ""
            sub = f" (a kind of {parent})" if parent and parent != "object" else ""
            lines.append(f"- {t}{sub}: {meaning}".rstrip(": "))
    if model.constants:
        lines.append("Constants (already declared; never list them as objects):")
        for c in sorted(model.constants):
            meaning = glossary.constants.get(c, "") if glossary else ""
            lines.append(f"- {c} - {model.constants[c]}" + (f": {meaning}" if meaning else ""))
    lines.append("Predicates (name(argument types): meaning):")
    for name in sorted(model.predicates):
        sig = model.predicates[name]
        gloss = glossary.predicates.get(name) if glossary else None
        meaning = fill(gloss.meaning, [f"<{i}>" for i in range(sig.arity)]) if gloss else ""
        derived = " (derived from the other facts: a goal only, never an initial fact)"
        lines.append(f"- {name}({_arg_list(model, name)})" + (f": {meaning}" if meaning else "")
                     + (derived if name in model.derived else ""))
    if model.function_sigs:
        lines.append("Numeric functions (name(argument types) = a whole number >= 0, in "
                     "'numbers'; give every value the task states):")
        for name in sorted(model.function_sigs):
            sig = model.function_sigs[name]
            args = ", ".join("|".join(t) for t in sig.arg_types)
            fgloss = glossary.functions.get(name) if glossary else None
            meaning = fill(fgloss.meaning, [f"<{i}>" for i in range(sig.arity + 1)]) if fgloss else ""
            lines.append(f"- {name}({args})" + (f": {meaning}" if meaning else ""))
    return "\n".join(lines)
