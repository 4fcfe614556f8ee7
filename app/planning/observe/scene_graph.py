"""Turn a scene-graph observation (DELTA's shape) into initial facts, driven by the domain.yaml.

A scene graph says what a robot sees: rooms, the items in each room (each with ``accessible``,
``affordance`` and ``state``; a container lists what it holds under ``content``), each room's
``neighbor`` rooms, and the ``agent`` with its ``position`` and ``state``::

    {"name": "allensville",
     "rooms": {"kitchen": {"items": {"fork": {"accessible": true, "affordance": ["pick"],
                                              "state": "free"}, ...},
                           "neighbor": ["corridor_3", "dining_room"]}, ...},
     "agent": {"position": "living_room", "state": "hand-free"}}

``scene_graph_facts`` maps it to an ``Extraction`` (objects and init facts, goal empty) with
no per-domain code: the ``scene_graph`` section of the domain's ``domain.yaml`` says which
type and predicate each part of the graph becomes::

    scene_graph:
      rooms:
        type: room                 # every room of the graph is an object of this type
        neighbor: neighbor         # (neighbor ROOM OTHER) for each OTHER the room lists
      agent:
        name: robot                # the robot's object name
        type: agent
        at: agent_at               # (agent_at robot POSITION)
        default_room: living_room  # where the robot starts when the graph gives no known room
        facts: [battery_full]      # optional: unary predicates that always hold of the robot
        states:                    # optional: an agent state value -> unary predicates
          battery-full: [battery_full]
      items:
        type: item                 # every item, nested content included, is of this type
        at: item_at                # (item_at ITEM ROOM) for an item lying in a room
        inside: item_in            # optional: (item_in CONTENT CONTAINER); without it a
                                   # container's content lies in the container's room
        facts:                     # unary predicates of an item, one rule each; a rule
          - predicate: item_accessible   # applies when all of its conditions hold
            accessible: true
          - predicate: item_pickable
            affordance: pick             # has every affordance named (a name or a list)
            not_affordance: load         # has none of these
          - predicate: item_empty
            affordance: load
            not_state: loaded            # state has none of these (state: has all of them)
          - predicate: item_is_sink
            name: "sink(_[0-9]+)?"       # the whole item name matches this regex
            keep: true                   # pruning never drops an item this rule matches
      facts:                       # optional: constant facts, as in the extraction JSON
        - {predicate: ..., args: [...]}

An item without ``accessible`` is taken as out of reach. A room listed as its own neighbour
adds no fact. An item's ``state`` is one value, a comma-separated list of values ("closed,
off"), or a JSON list. Graph names are normalised as ``app.planning.model.names.normalise`` does
(case, spaces); two graph names that become one are an error, not a merge. Objects a goal
names that no graph shows (the PC ``my_pc`` to be assembled) are for the goal's extraction
to declare.

Pruning: the full graph lists every item of the house (about 45 in DELTA's scenes), most of
them irrelevant to a goal, and each one enlarges the optimal planner's search: with all of
them, DELTA's tasks mostly do not solve optimally within 40 s; pruned, they take seconds.
Passing ``relevant`` (the object names a goal mentions) keeps only those items, items matched
by a ``keep: true`` rule (tools such as a mop or a rubbish bin that a goal needs without
naming), and the content of every container kept. Rooms are always kept: any of them may lie
on the way.

A malformed graph or spec raises ``SceneGraphError`` naming the offending part.
"""

from __future__ import annotations

import re
from collections.abc import Collection, Iterator, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from app.planning.model.errors import PlanningError
from app.planning.model.extraction import Extraction, Fact, ObjectDecl
from app.planning.model.fields import text_field, text_list
from app.planning.model.names import normalise

# Keys a rule may carry besides ``predicate``: the conditions it tests, and ``keep``.
_RULE_KEYS = frozenset(
    {"predicate", "name", "accessible", "affordance", "not_affordance", "state", "not_state",
     "keep"}
)
# A scene graph nests content inside items; deeper than this is surely not a house.
MAX_CONTENT_DEPTH = 8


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


def is_scene_graph(observation: Any) -> bool:
    """Tell whether ``observation`` has the shape of a scene graph: ``rooms``, a mapping.

    Only the outline is looked at, so that a graph with a malformed room is still taken for
    a graph and ``scene_graph_facts`` can say what is wrong with it.
    """
    return isinstance(observation, Mapping) and isinstance(observation.get("rooms"), Mapping)


def scene_graph_facts(
    spec: Mapping[str, Any], graph: Mapping[str, Any], *, relevant: Collection[str] | None = None
) -> Extraction:
    """Return the objects and initial facts ``graph`` states, as ``spec`` maps them.

    ``relevant``, when given, prunes the items to those it names (see the module docstring).
    Raises ``SceneGraphError`` when the spec or the graph is malformed.
    """
    checked = parse_spec(spec)
    rooms, neighbors = _rooms(graph)
    items = _items(graph)
    _check_distinct(checked, rooms, items)
    if relevant is not None:
        items = _prune(items, checked.item_rules, {normalise(n) for n in relevant})
    agent_room, agent_states = _agent(graph, checked, set(rooms))

    objects = [ObjectDecl(checked.agent_name, checked.agent_type)]
    objects += [ObjectDecl(room, checked.room_type) for room in rooms]
    objects += [ObjectDecl(item.name, checked.item_type) for item in items]

    init = [Fact(checked.neighbor, (room, other)) for room, other in neighbors]
    init.append(Fact(checked.agent_at, (checked.agent_name, agent_room)))
    agent_preds = list(checked.agent_facts)
    for state in sorted(agent_states):
        agent_preds += checked.agent_states.get(state, ())
    init += [Fact(p, (checked.agent_name,)) for p in dict.fromkeys(agent_preds)]
    for item in items:
        if item.container is not None and checked.item_inside is not None:
            init.append(Fact(checked.item_inside, (item.name, item.container)))
        else:
            init.append(Fact(checked.item_at, (item.name, item.room)))
        init += [Fact(r.predicate, (item.name,)) for r in checked.item_rules if r.matches(item)]
    init += checked.facts
    return Extraction(objects=tuple(objects), init=tuple(dict.fromkeys(init)))


# --- the spec -------------------------------------------------------------------------------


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


# --- the graph ------------------------------------------------------------------------------


def _rooms(graph: Mapping[str, Any]) -> tuple[list[str], list[tuple[str, str]]]:
    """Return the room names and the (room, neighbour) pairs, in the graph's order."""
    if not is_scene_graph(graph):
        raise SceneGraphError(
            "the observation is not a scene graph: it needs 'rooms', a mapping of room names "
            "to objects with 'items' and 'neighbor'"
        )
    raw_rooms: Mapping[str, Any] = graph["rooms"]
    if not raw_rooms:
        raise SceneGraphError("the scene graph has no rooms")
    rooms = _distinct([str(r) for r in raw_rooms], "room")
    known = set(rooms)
    pairs: dict[tuple[str, str], None] = {}
    for name, room in zip(rooms, raw_rooms.values(), strict=True):
        if not isinstance(room, Mapping):
            raise SceneGraphError(f"room '{name}' must be an object with 'items' and 'neighbor'")
        listed = room.get("neighbor") or []
        if not isinstance(listed, list):
            raise SceneGraphError(f"room '{name}': 'neighbor' must be a list of room names")
        for other in listed:
            other_name = normalise(_graph_name(other, f"a neighbour of room '{name}'"))
            if other_name not in known:
                raise SceneGraphError(
                    f"room '{name}' lists neighbour '{other_name}', which is not a room of the "
                    "graph"
                )
            if other_name != name:
                pairs[(name, other_name)] = None
    return rooms, list(pairs)


def _items(graph: Mapping[str, Any]) -> list[GraphItem]:
    items: list[GraphItem] = []
    for raw_name, room in graph["rooms"].items():
        name = normalise(str(raw_name))
        raw_items = room.get("items") or {}
        if not isinstance(raw_items, Mapping):
            raise SceneGraphError(f"room '{name}': 'items' must map item names to objects")
        items.extend(_walk_items(raw_items, name, None, 0))
    _distinct([i.name for i in items], "item")
    return items


def _walk_items(
    raw_items: Mapping[str, Any], room: str, container: str | None, depth: int
) -> Iterator[GraphItem]:
    if depth > MAX_CONTENT_DEPTH:
        raise SceneGraphError(f"content nests deeper than {MAX_CONTENT_DEPTH} levels in '{room}'")
    for raw_name, raw in raw_items.items():
        name = normalise(_graph_name(raw_name, f"an item in room '{room}'"))
        if not isinstance(raw, Mapping):
            raise SceneGraphError(f"item '{name}' in room '{room}' must be an object")
        accessible = raw.get("accessible", False)
        if not isinstance(accessible, bool):
            raise SceneGraphError(f"item '{name}': 'accessible' must be true or false")
        affordances = raw.get("affordance") or []
        if not isinstance(affordances, list) or not all(isinstance(a, str) for a in affordances):
            raise SceneGraphError(f"item '{name}': 'affordance' must be a list of names")
        yield GraphItem(
            name=name,
            room=room,
            container=container,
            accessible=accessible,
            affordances=frozenset(normalise(a) for a in affordances),
            states=_states(raw.get("state"), f"item '{name}'"),
        )
        content = raw.get("content") or {}
        if not isinstance(content, Mapping):
            raise SceneGraphError(f"item '{name}': 'content' must map item names to objects")
        yield from _walk_items(content, room, name, depth + 1)


def _states(value: Any, where: str) -> frozenset[str]:
    """Read a state: one value, values separated by commas, or a list of values."""
    if value is None:
        return frozenset()
    if isinstance(value, str):
        value = value.split(",")
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise SceneGraphError(f"{where}: 'state' must be a name, comma-separated names or a list")
    return frozenset(normalise(v) for v in value if v.strip())


def _agent(
    graph: Mapping[str, Any], spec: SceneGraphSpec, rooms: set[str]
) -> tuple[str, frozenset[str]]:
    """Return the robot's start room and its states.

    The graph's ``agent.position`` wins when it names a room of the graph; otherwise the
    spec's ``default_room``, which must then be a room of the graph.
    """
    agent = graph.get("agent") or {}
    if not isinstance(agent, Mapping):
        raise SceneGraphError("'agent' must be an object with 'position' and 'state'")
    position = agent.get("position")
    if isinstance(position, str) and normalise(position) in rooms:
        room = normalise(position)
    elif spec.default_room is not None and spec.default_room in rooms:
        room = spec.default_room
    else:
        raise SceneGraphError(
            f"the robot's position {position!r} is not a room of the graph, and the domain's "
            f"default room {spec.default_room!r} is not one either"
        )
    return room, _states(agent.get("state"), "the agent")


def _prune(items: list[GraphItem], rules: tuple[ItemRule, ...], names: set[str]) -> list[GraphItem]:
    keep = {
        item.name
        for item in items
        if item.name in names or any(r.keep and r.matches(item) for r in rules)
    }
    # A kept container keeps its content: without it the container could never be emptied.
    changed = True
    while changed:
        grown = keep | {i.name for i in items if i.container in keep}
        changed = grown != keep
        keep = grown
    return [item for item in items if item.name in keep]


def _check_distinct(spec: SceneGraphSpec, rooms: list[str], items: list[GraphItem]) -> None:
    seen: dict[str, str] = {spec.agent_name: "the robot"}
    for name, what in [(r, "a room") for r in rooms] + [(i.name, "an item") for i in items]:
        if name in seen:
            raise SceneGraphError(f"'{name}' names both {seen[name]} and {what}")
        seen[name] = what


def _distinct(names: list[str], what: str) -> list[str]:
    result: list[str] = []
    for raw in names:
        name = normalise(_graph_name(raw, f"a {what}"))
        if name in result:
            raise SceneGraphError(f"two {what}s of the graph are both called '{name}'")
        result.append(name)
    return result


def _graph_name(value: Any, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise SceneGraphError(f"{where} must have a non-empty name, got {value!r}")
    return value
