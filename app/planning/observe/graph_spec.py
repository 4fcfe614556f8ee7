"""The ``scene_graph`` section of a domain.yaml (see ``scene_graph``), checked and typed, and
the graph item its rules are tested against."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from app.planning.model.errors import PlanningError
from app.planning.model.extraction import Fact
from app.planning.model.fields import text_field, text_list
from app.planning.model.names import normalise

# Keys a rule may carry besides ``predicate``: the conditions it tests, and ``keep``.
_RULE_KEYS = frozenset(
    {"predicate", "name", "accessible", "affordance", "not_affordance", "state", "not_state",
     "keep"}
)


class SceneGraphError(PlanningError):
    """A scene graph, or a domain's ``scene_graph`` section, is not shaped as documented."""

    code = "invalid_scene_graph"


@dataclass(frozen=True)
class ItemRule:
    """One ``items.facts`` rule: the unary predicate and the conditions under which it holds."""

    predicate: str
    name: re.Pattern[str] | None = None
    accessible: bool | None = None
    affordances: frozenset[str] = frozenset()
    not_affordances: frozenset[str] = frozenset()
    states: frozenset[str] = frozenset()
    not_states: frozenset[str] = frozenset()
    keep: bool = False

    def matches(self, item: GraphItem) -> bool:
        """Tell whether every condition of the rule holds of ``item``."""
        return (
            (self.name is None or self.name.fullmatch(item.name) is not None)
            and (self.accessible is None or self.accessible == item.accessible)
            and self.affordances <= item.affordances
            and not self.not_affordances & item.affordances
            and self.states <= item.states
            and not self.not_states & item.states
        )


@dataclass(frozen=True)
class SceneGraphSpec:
    """The ``scene_graph`` section of a domain.yaml, checked."""

    room_type: str
    neighbor: str
    agent_name: str
    agent_type: str
    agent_at: str
    default_room: str | None
    agent_facts: tuple[str, ...]
    agent_states: Mapping[str, tuple[str, ...]]
    item_type: str
    item_at: str
    item_inside: str | None
    item_rules: tuple[ItemRule, ...]
    facts: tuple[Fact, ...]


@dataclass(frozen=True)
class GraphItem:
    """An item of the graph, where it is, and what the graph says of it."""

    name: str
    room: str
    container: str | None
    accessible: bool
    affordances: frozenset[str]
    states: frozenset[str]



def parse_spec(spec: Mapping[str, Any]) -> SceneGraphSpec:
    """Check a ``scene_graph`` section and return it typed. Raises ``SceneGraphError``."""
    if not isinstance(spec, Mapping):
        raise SceneGraphError("the scene_graph spec must be a mapping")
    rooms = _section(spec, "rooms")
    agent = _section(spec, "agent")
    items = _section(spec, "items")
    default_room = agent.get("default_room")
    if default_room is not None:
        default_room = normalise(_name(default_room, "scene_graph.agent.default_room"))
    raw_states = agent.get("states") or {}
    if not isinstance(raw_states, Mapping):
        raise SceneGraphError("scene_graph.agent.states must map a state to predicates")
    inside = items.get("inside")
    raw_rules = items.get("facts") or []
    if not isinstance(raw_rules, list):
        raise SceneGraphError("scene_graph.items.facts must be a list of rules")
    return SceneGraphSpec(
        room_type=_name(rooms.get("type"), "scene_graph.rooms.type"),
        neighbor=_name(rooms.get("neighbor"), "scene_graph.rooms.neighbor"),
        agent_name=normalise(_name(agent.get("name"), "scene_graph.agent.name")),
        agent_type=_name(agent.get("type"), "scene_graph.agent.type"),
        agent_at=_name(agent.get("at"), "scene_graph.agent.at"),
        default_room=default_room,
        agent_facts=_names(agent.get("facts"), "scene_graph.agent.facts"),
        agent_states=MappingProxyType(
            {
                normalise(str(state)): _names(preds, f"scene_graph.agent.states.{state}")
                for state, preds in raw_states.items()
            }
        ),
        item_type=_name(items.get("type"), "scene_graph.items.type"),
        item_at=_name(items.get("at"), "scene_graph.items.at"),
        item_inside=None if inside is None else _name(inside, "scene_graph.items.inside"),
        item_rules=tuple(_rule(r, f"scene_graph.items.facts[{i}]") for i, r in enumerate(raw_rules)),
        facts=_facts(spec.get("facts")),
    )


def spec_predicates(spec: SceneGraphSpec) -> dict[str, int]:
    """Return every predicate the spec may produce, with its arity (for checks against a domain)."""
    arities = {spec.neighbor: 2, spec.agent_at: 2, spec.item_at: 2}
    if spec.item_inside is not None:
        arities[spec.item_inside] = 2
    for pred in spec.agent_facts:
        arities[pred] = 1
    for preds in spec.agent_states.values():
        for pred in preds:
            arities[pred] = 1
    for rule in spec.item_rules:
        arities[rule.predicate] = 1
    for fact in spec.facts:
        arities[fact.predicate] = len(fact.args)
    return arities


def _section(spec: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    value = spec.get(key)
    if not isinstance(value, Mapping):
        raise SceneGraphError(f"scene_graph.{key} must be a mapping")
    return value


def _name(value: Any, where: str) -> str:
    return text_field(value, where, SceneGraphError, "name")


def _names(value: Any, where: str) -> tuple[str, ...]:
    return text_list(value, where, SceneGraphError, "name")


def _rule(raw: Any, where: str) -> ItemRule:
    if not isinstance(raw, Mapping):
        raise SceneGraphError(f"{where} must be a mapping with a 'predicate'")
    unknown = sorted(str(k) for k in raw if k not in _RULE_KEYS)
    if unknown:
        raise SceneGraphError(f"{where} has unknown keys: {', '.join(unknown)}")
    pattern = raw.get("name")
    compiled: re.Pattern[str] | None = None
    if pattern is not None:
        try:
            compiled = re.compile(_name(pattern, f"{where}.name"))
        except re.error as exc:
            raise SceneGraphError(f"{where}.name is not a valid regex: {exc}") from exc
    accessible = raw.get("accessible")
    if accessible is not None and not isinstance(accessible, bool):
        raise SceneGraphError(f"{where}.accessible must be true or false")
    keep = raw.get("keep", False)
    if not isinstance(keep, bool):
        raise SceneGraphError(f"{where}.keep must be true or false")
    return ItemRule(
        predicate=_name(raw.get("predicate"), f"{where}.predicate"),
        name=compiled,
        accessible=accessible,
        affordances=_word_set(raw.get("affordance"), f"{where}.affordance"),
        not_affordances=_word_set(raw.get("not_affordance"), f"{where}.not_affordance"),
        states=_word_set(raw.get("state"), f"{where}.state"),
        not_states=_word_set(raw.get("not_state"), f"{where}.not_state"),
        keep=keep,
    )


def _word_set(value: Any, where: str) -> frozenset[str]:
    return frozenset(normalise(v) for v in _names(value, where))


def _facts(value: Any) -> tuple[Fact, ...]:
    if value is None:
        return ()
    if not isinstance(value, list):
        raise SceneGraphError("scene_graph.facts must be a list of facts")
    facts: list[Fact] = []
    for i, raw in enumerate(value):
        where = f"scene_graph.facts[{i}]"
        if not isinstance(raw, Mapping):
            raise SceneGraphError(f"{where} must be a mapping with 'predicate' and 'args'")
        args = raw.get("args") or []
        if not isinstance(args, list):
            raise SceneGraphError(f"{where}.args must be a list of names")
        facts.append(
            Fact(
                _name(raw.get("predicate"), f"{where}.predicate"),
                tuple(normalise(_name(a, f"{where}.args[{j}]")) for j, a in enumerate(args)),
            )
        )
    return tuple(facts)
