"""A domain's glossary: plain-English meanings and phrase templates for its vocabulary.

Read from ``domain.yaml`` (see domains/README.md). Used in prompts, by the rule-based extractor,
and to say plans and diagnostics in plain words.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from app.planning.model.errors import PlanningError
from app.planning.model.fields import text_field, text_list

_SLOT = re.compile(r"\{(\d+)\}")


class GlossaryError(PlanningError):
    """A glossary is malformed or does not match its domain."""

    code = "invalid_glossary"


@dataclass(frozen=True)
class TypeGloss:
    name: str
    meaning: str
    nouns: tuple[str, ...]
    numerals: str | None = None
    """A name pattern ("n{}") for objects that stand for numbers: the text's numbers name them."""


@dataclass(frozen=True)
class PredicateGloss:
    name: str
    meaning: str
    templates: tuple[str, ...]
    negated_templates: tuple[str, ...] = ()
    count_templates: tuple[str, ...] = ()
    """Phrases of a count that pair two counted nouns ("{0} for {1}": "3 dispensers for 3
    ingredients"): the fact holds of the i-th object of each."""


@dataclass(frozen=True)
class ActionGloss:
    name: str
    meaning: str
    template: str


@dataclass(frozen=True)
class Glossary:
    types: Mapping[str, TypeGloss]
    constants: Mapping[str, str]
    predicates: Mapping[str, PredicateGloss]
    actions: Mapping[str, ActionGloss]


def template_slots(template: str) -> list[int]:
    """Return the argument indices a template names, in order of appearance."""
    return [int(m.group(1)) for m in _SLOT.finditer(template)]


def fill(template: str, args: tuple[str, ...] | list[str]) -> str:
    """Fill a template's ``{i}`` slots with ``args`` (missing ones stay as ``?``)."""
    return _SLOT.sub(lambda m: args[int(m.group(1))] if int(m.group(1)) < len(args) else "?",
                     template)


def _str(value: Any, where: str) -> str:
    return text_field(value, where, GlossaryError)


def _strs(value: Any, where: str) -> tuple[str, ...]:
    return text_list(value, where, GlossaryError)


def _section(data: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    value = data.get(key) or {}
    if not isinstance(value, Mapping):
        raise GlossaryError(f"'{key}' must be a mapping")
    return value


def _entry(value: Any, where: str) -> Mapping[str, Any]:
    if isinstance(value, str):
        return {"meaning": value}
    if not isinstance(value, Mapping):
        raise GlossaryError(f"{where} must be a mapping")
    return value


def _numerals(value: Any, where: str) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or value.count("{}") != 1 or not value.replace("{}", "0"):
        raise GlossaryError(f"{where} must be a name pattern with one '{{}}' for the number, "
                            "like 'n{}'")
    return value


def parse_glossary(data: Mapping[str, Any]) -> Glossary:
    """Read the glossary sections of a ``domain.yaml`` mapping. Raises ``GlossaryError``."""
    types: dict[str, TypeGloss] = {}
    for name, raw in _section(data, "types").items():
        entry = _entry(raw, f"types.{name}")
        types[str(name)] = TypeGloss(
            str(name),
            _str(entry.get("meaning"), f"types.{name}.meaning"),
            _strs(entry.get("nouns"), f"types.{name}.nouns") or (str(name),),
            _numerals(entry.get("numerals"), f"types.{name}.numerals"),
        )
    constants = {
        str(name): _str(raw, f"constants.{name}")
        for name, raw in _section(data, "constants").items()
    }
    predicates: dict[str, PredicateGloss] = {}
    for name, raw in _section(data, "predicates").items():
        entry = _entry(raw, f"predicates.{name}")
        predicates[str(name)] = PredicateGloss(
            str(name),
            _str(entry.get("meaning"), f"predicates.{name}.meaning"),
            _strs(entry.get("templates"), f"predicates.{name}.templates"),
            _strs(entry.get("negated_templates"), f"predicates.{name}.negated_templates"),
            _strs(entry.get("count_templates"), f"predicates.{name}.count_templates"),
        )
    actions: dict[str, ActionGloss] = {}
    for name, raw in _section(data, "actions").items():
        entry = _entry(raw, f"actions.{name}")
        actions[str(name)] = ActionGloss(
            str(name),
            _str(entry.get("meaning"), f"actions.{name}.meaning"),
            _str(entry.get("template"), f"actions.{name}.template"),
        )
    return Glossary(
        types=MappingProxyType(types),
        constants=MappingProxyType(constants),
        predicates=MappingProxyType(predicates),
        actions=MappingProxyType(actions),
    )
