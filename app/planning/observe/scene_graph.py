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

from collections.abc import Collection, Mapping
from typing import Any

from app.planning.model.extraction import Extraction, Fact, ObjectDecl
from app.planning.model.names import normalise
from app.planning.observe.graph_reading import (
    MAX_CONTENT_DEPTH,
    check_distinct,
    is_scene_graph,
    prune_items,
    read_agent,
    read_items,
    read_rooms,
)
from app.planning.observe.graph_spec import (
    GraphItem,
    ItemRule,
    SceneGraphError,
    SceneGraphSpec,
    parse_spec,
    spec_predicates,
)

__all__ = [
    "MAX_CONTENT_DEPTH", "GraphItem", "ItemRule", "SceneGraphError", "SceneGraphSpec",
    "is_scene_graph", "parse_spec", "scene_graph_facts", "spec_predicates",
]


def scene_graph_facts(
    spec: Mapping[str, Any], graph: Mapping[str, Any], *, relevant: Collection[str] | None = None
) -> Extraction:
    """Return the objects and initial facts ``graph`` states, as ``spec`` maps them.

    ``relevant``, when given, prunes the items to those it names (see the module docstring).
    Raises ``SceneGraphError`` when the spec or the graph is malformed.
    """
    checked = parse_spec(spec)
    rooms, neighbors = read_rooms(graph)
    items = read_items(graph)
    check_distinct(checked, rooms, items)
    if relevant is not None:
        items = prune_items(items, checked.item_rules, {normalise(n) for n in relevant})
    agent_room, agent_states = read_agent(graph, checked, set(rooms))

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
