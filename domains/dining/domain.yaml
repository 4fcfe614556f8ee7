id: dining
title: Dining table setting
description: >
  A household robot with one hand sets the dining table. It walks between neighbouring rooms,
  picks up one item at a time (only items that can be picked up and that it can reach), puts
  items down in a room, and places a carried item on the dining table when it stands in the
  table's room; a placed item stays on the table. Tasks name the tableware to set; the map,
  where each item lies and what it affords usually come from the robot's scene graph.
planner:
  config: seq-opt-ipdb

types:
  agent:
    meaning: the household robot
    nouns: [robot, robots, agent]
  room:
    meaning: a room of the home the robot can walk into
    nouns: [room, rooms]
  item:
    meaning: a thing in the home, tableware or furniture such as the dining table
    nouns: [item, items, object, objects, thing, things]

predicates:
  neighbor:
    meaning: "the robot can walk directly from {0} into {1}"
    templates: ["{0} leads to {1}", "{0} is next to {1}", "{0} is connected to {1}"]
  agent_at:
    meaning: "robot {0} is in room {1}"
    templates: ["{0} is in the {1}", "{0} is at the {1}"]
  item_at:
    meaning: "item {0} lies in room {1}"
    templates: ["{0} lies in the {1}", "{0} can be found in the {1}"]
  item_on:
    meaning: "item {0} has been placed on {1}"
    templates: ["{0} is on {1}", "{0} is placed on {1}"]
    negated_templates: ["{0} is not on {1}"]
  item_pickable:
    meaning: "{0} can be picked up and carried"
    templates: ["{0} can be picked up", "{0} is pickable"]
  item_accessible:
    meaning: "the robot can reach {0}"
    templates: ["{0} is accessible", "{0} can be reached"]
  item_is_dining_table:
    meaning: "{0} is a dining table"
    templates: ["{0} is a dining table", "{0} is the dining table"]
  agent_loaded:
    meaning: "robot {0} carries something"
    templates: ["{0} has its hand full", "{0} is loaded"]
    negated_templates: ["{0} has its hand free", "{0} is not loaded"]
  agent_has_item:
    meaning: "robot {0} carries item {1}"
    templates: ["{0} holds {1}", "{0} carries {1}"]

actions:
  goto:
    meaning: walk into a neighbouring room
    template: "{0} walks from the {1} to the {2}"
  pick:
    meaning: take an item lying in the robot's room into the empty hand
    template: "{0} picks up {1} in the {2}"
  drop:
    meaning: put the carried item down in the robot's room
    template: "{0} puts {1} down in the {2}"
  place_on:
    meaning: set the carried item on the dining table in the robot's room
    template: "{0} places {1} on {2} in the {3}"

example:
  task: >
    The robot is in the kitchen. The kitchen is next to the dining_room. The dining_room is
    next to the kitchen. The fork lies in the kitchen. The table lies in the dining_room. The
    fork can be picked up. The fork is accessible. The table is a dining table. Your goal is
    that the fork is on the table.
  extraction:
    objects:
      - {name: robot, type: agent}
      - {name: kitchen, type: room}
      - {name: dining_room, type: room}
      - {name: fork, type: item}
      - {name: table, type: item}
    init:
      - {predicate: agent_at, args: [robot, kitchen]}
      - {predicate: neighbor, args: [kitchen, dining_room]}
      - {predicate: neighbor, args: [dining_room, kitchen]}
      - {predicate: item_at, args: [fork, kitchen]}
      - {predicate: item_at, args: [table, dining_room]}
      - {predicate: item_pickable, args: [fork]}
      - {predicate: item_accessible, args: [fork]}
      - {predicate: item_is_dining_table, args: [table]}
    goal:
      - {predicate: item_on, args: [fork, table]}

scene_graph:
  rooms:
    type: room
    neighbor: neighbor
  agent:
    name: robot
    type: agent
    at: agent_at
    default_room: living_room
  items:
    type: item
    at: item_at
    facts:
      - {predicate: item_accessible, accessible: true}
      - {predicate: item_pickable, affordance: pick}
      - {predicate: item_is_dining_table, name: "dining_table(_[0-9]+)?", keep: true}
