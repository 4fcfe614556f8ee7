"""A scene graph's rooms, items and agent read and checked (see ``scene_graph``), and the items
a goal needs kept."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

from app.planning.model.names import normalise
from app.planning.observe.graph_spec import GraphItem, ItemRule, SceneGraphError, SceneGraphSpec

# A scene graph nests content inside items; deeper than this is surely not a house.
MAX_CONTENT_DEPTH = 8


def is_scene_graph(observation: Any) -> bool:
    """Tell whether ``observation`` has the shape of a scene graph: ``rooms``, a mapping.

    Only the outline is looked at, so that a graph with a malformed room is still taken for
    a graph and ``scene_graph_facts`` can say what is wrong with it.
    """
    return isinstance(observation, Mapping) and isinstance(observation.get("rooms"), Mapping)


def read_rooms(graph: Mapping[str, Any]) -> tuple[list[str], list[tuple[str, str]]]:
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


def read_items(graph: Mapping[str, Any]) -> list[GraphItem]:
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


def read_agent(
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


def prune_items(items: list[GraphItem], rules: tuple[ItemRule, ...], names: set[str]) -> list[GraphItem]:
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


def check_distinct(spec: SceneGraphSpec, rooms: list[str], items: list[GraphItem]) -> None:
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
