"""A domain's glossary: plain-English meanings and phrase templates for its vocabulary.

Read from ``domain.yaml`` (see domains/README.md). Used in prompts, by the rule-based extractor,
and to say plans and diagnostics in plain words.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from types import MappingProxyType
from typing import Any

from app.planning.model.errors import PlanningError
from app.planning.model.fields import text_field, text_list

_SLOT = re.compile(r"\{(\d+)\}")


class GlossaryError(PlanningError):
    """A glossary is malformed or does not match its domain."""

    code = "invalid_glossary"


class Picture(StrEnum):
    """How the dashboard draws a state of the domain (``picture:`` in ``domain.yaml``)."""

    STATE = "state"
    """Any domain: objects by type, unary facts as tags, binary relations as a graph."""
    BLOCKS = "blocks"
    """Towers on a table and an arm: ``on``, ``on-table``/``ontable``, ``holding``."""
    GRID = "grid"
    """Places on a grid or graph and a robot: ``connected``/``up``/``down``/…, ``at-robot``."""
    ROOMS = "rooms"
    """Rooms, robots with grippers, balls: ``at-robby``, ``at``, ``carry``, ``free``."""


@dataclass(frozen=True)
class TypeGloss:
    name: str
    meaning: str
    nouns: tuple[str, ...]
    numerals: str | None = None
    """A name pattern ("n{}") for objects that stand for numbers: the text's numbers name them."""
    up_to: tuple[str, ...] = ()
    """Sentences ("the maximum height is {}") that give the largest number K: objects 0..K."""
    chain: tuple[str, ...] = ()
    """Sentences ("{1} is one block higher than {0}") each pair of consecutively numbered
    objects of the type states: {0} is numbered k, {1} k + 1."""
    drafted: bool = False
    """Written by ``draft`` from the PDDL's names, not by a person."""


@dataclass(frozen=True)
class PredicateGloss:
    name: str
    meaning: str
    templates: tuple[str, ...]
    negated_templates: tuple[str, ...] = ()
    count_templates: tuple[str, ...] = ()
    """Phrases of a count that pair two counted nouns ("{0} for {1}": "3 dispensers for 3
    ingredients"): the fact holds of the i-th object of each."""
    drafted: bool = False


@dataclass(frozen=True)
class DefaultGloss:
    """A fact that holds unless the text says otherwise, stated in the templates' wording."""

    states: str
    """A sentence read like the text's ("every tile is clear"); a type noun ranges over the
    task's objects of that type, and a name the task lacks makes it state nothing."""
    goal: bool = False
    unless: tuple[str, ...] = ()
    """Predicates whose stated facts about the default fact's first argument (in any argument
    position) cancel it; a stated fact of its own predicate with that first argument always does."""


@dataclass(frozen=True)
class ActionGloss:
    name: str
    meaning: str
    template: str
    drafted: bool = False


@dataclass(frozen=True)
class FunctionGloss:
    """A numeric function (an action cost): its templates name its arguments {0}..{n-1} and
    its value {n} ("the road from {0} to {1} is {2} long")."""

    name: str
    meaning: str
    templates: tuple[str, ...]
    drafted: bool = False


@dataclass(frozen=True)
class Glossary:
    types: Mapping[str, TypeGloss]
    constants: Mapping[str, str]
    predicates: Mapping[str, PredicateGloss]
    actions: Mapping[str, ActionGloss]
    defaults: tuple[DefaultGloss, ...] = ()
    functions: Mapping[str, FunctionGloss] = field(
        default_factory=lambda: MappingProxyType({}))
    picture: Picture = Picture.STATE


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


def _drafted(entry: Mapping[str, Any], where: str) -> bool:
    value = entry.get("drafted", False)
    if not isinstance(value, bool):
        raise GlossaryError(f"{where}.drafted must be true or false, not {value!r}")
    return value


def _numerals(value: Any, where: str) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or value.count("{}") != 1 or not value.replace("{}", "0"):
        raise GlossaryError(f"{where} must be a name pattern with one '{{}}' for the number, "
                            "like 'n{}'")
    return value


def _up_to(value: Any, numerals: str | None, where: str) -> tuple[str, ...]:
    phrases = _strs(value, where)
    if phrases and numerals is None:
        raise GlossaryError(f"{where} needs 'numerals', the name pattern of the numbered objects")
    for phrase in phrases:
        if phrase.count("{}") != 1 or template_slots(phrase):
            raise GlossaryError(f"{where}: {phrase!r} must have one '{{}}' for the largest number")
    return phrases


def _chain(value: Any, where: str) -> tuple[str, ...]:
    phrases = _strs(value, where)
    for phrase in phrases:
        if sorted(template_slots(phrase)) != [0, 1]:
            raise GlossaryError(f"{where}: {phrase!r} must name {{0}} (numbered k) and {{1}} "
                                "(numbered k + 1) once each")
    return phrases


def _defaults(data: Mapping[str, Any]) -> tuple[DefaultGloss, ...]:
    section = _section(data, "defaults")
    unknown = sorted(set(section) - {"init", "goal"})
    if unknown:
        raise GlossaryError(f"defaults: only 'init' and 'goal' lists, not {', '.join(unknown)}")
    found: list[DefaultGloss] = []
    for part in ("init", "goal"):
        entries = section.get(part) or []
        if not isinstance(entries, list):
            raise GlossaryError(f"defaults.{part} must be a list")
        for position, raw in enumerate(entries):
            where = f"defaults.{part}[{position}]"
            entry = {"states": raw} if isinstance(raw, str) else raw
            if not isinstance(entry, Mapping) or set(entry) - {"states", "unless"}:
                raise GlossaryError(f"{where} must be a sentence or a mapping of 'states' and "
                                    "'unless'")
            found.append(DefaultGloss(_str(entry.get("states"), f"{where}.states"), part == "goal",
                                      _strs(entry.get("unless"), f"{where}.unless")))
    return tuple(found)


def _picture(value: Any) -> Picture:
    if value is None:
        return Picture.STATE
    try:
        return Picture(value)
    except ValueError:
        raise GlossaryError(f"picture {value!r} is not one of "
                            f"{', '.join(p.value for p in Picture)}") from None


def parse_glossary(data: Mapping[str, Any]) -> Glossary:
    """Read the glossary sections of a ``domain.yaml`` mapping. Raises ``GlossaryError``."""
    types: dict[str, TypeGloss] = {}
    for name, raw in _section(data, "types").items():
        entry = _entry(raw, f"types.{name}")
        numerals = _numerals(entry.get("numerals"), f"types.{name}.numerals")
        types[str(name)] = TypeGloss(
            str(name),
            _str(entry.get("meaning"), f"types.{name}.meaning"),
            _strs(entry.get("nouns"), f"types.{name}.nouns") or (str(name),),
            numerals,
            _up_to(entry.get("up_to"), numerals, f"types.{name}.up_to"),
            _chain(entry.get("chain"), f"types.{name}.chain"),
            _drafted(entry, f"types.{name}"),
        )
    # A constant is its meaning, or a mapping with one (a drafted constant says so there).
    constants = {
        str(name): _str(_entry(raw, f"constants.{name}").get("meaning"), f"constants.{name}")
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
            _drafted(entry, f"predicates.{name}"),
        )
    actions: dict[str, ActionGloss] = {}
    for name, raw in _section(data, "actions").items():
        entry = _entry(raw, f"actions.{name}")
        actions[str(name)] = ActionGloss(
            str(name),
            _str(entry.get("meaning"), f"actions.{name}.meaning"),
            _str(entry.get("template"), f"actions.{name}.template"),
            _drafted(entry, f"actions.{name}"),
        )
    functions: dict[str, FunctionGloss] = {}
    for name, raw in _section(data, "functions").items():
        entry = _entry(raw, f"functions.{name}")
        functions[str(name)] = FunctionGloss(
            str(name),
            _str(entry.get("meaning"), f"functions.{name}.meaning"),
            _strs(entry.get("templates"), f"functions.{name}.templates"),
            _drafted(entry, f"functions.{name}"),
        )
    return Glossary(
        types=MappingProxyType(types),
        constants=MappingProxyType(constants),
        predicates=MappingProxyType(predicates),
        actions=MappingProxyType(actions),
        defaults=_defaults(data),
        functions=MappingProxyType(functions),
        picture=_picture(data.get("picture")),
    )
