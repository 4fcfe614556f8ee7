id: office
title: Home office setup
description: >
  A household robot with one hand gathers furniture into a home office. It walks between
  neighbouring rooms and carries one item at a time. Ordinary items are picked up and put
  down; containers (loadable items such as a shelf or a locker) are carried the same way but
  only while empty. A container standing in the robot's room takes in one carried item, and
  unloading sets its content on the floor of that room and empties it. Tasks say which items
  to bring where and what should end up inside which container; the map, where each item
  lies, what it affords and what containers hold usually come from the robot's scene graph.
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
    meaning: a thing in the home, furniture, a container or what a container holds
    nouns: [item, items, object, objects, thing, things]

predicates:
  agent_at:
    meaning: "robot {0} is in room {1}"
    templates: ["{0} is in the {1}", "{0} is at the {1}"]
  item_at:
    meaning: "item {0} lies in room {1}"
    templates: ["{0} lies in the {1}", "{0} stands in the {1}", "{0} can be found in the {1}"]
  item_in:
    meaning: "item {0} is inside container {1}"
    templates: ["{0} is inside {1}", "{0} is stored in {1}"]
    negated_templates: ["{0} is not inside {1}"]
  item_pickable:
    meaning: "{0} can be picked up and carried"
    templates: ["{0} can be picked up", "{0} is pickable"]
  item_loadable:
    meaning: "{0} is a container that items can be loaded into"
    templates: ["{0} is loadable", "{0} is a container"]
  item_accessible:
    meaning: "the robot can reach {0}"
    templates: ["{0} is accessible", "{0} can be reached"]
  item_empty:
    meaning: "container {0} holds nothing"
    templates: ["{0} is empty"]
    negated_templates: ["{0} is not empty", "{0} is full"]
  neighbor:
    meaning: "the robot can walk directly from {0} into {1}"
    templates: ["{0} leads to {1}", "{0} is next to {1}", "{0} is connected to {1}"]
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
    meaning: take an ordinary item lying in the robot's room into the empty hand
    template: "{0} picks up {1} in the {2}"
  drop:
    meaning: put the carried ordinary item down in the robot's room
    template: "{0} puts {1} down in the {2}"
  pick_loadable:
    meaning: take an empty container standing in the robot's room into the empty hand
    template: "{0} picks up the empty container {1} in the {2}"
  drop_loadable:
    meaning: put the carried empty container down in the robot's room
    template: "{0} puts the container {1} down in the {2}"
  load:
    meaning: put the carried item into an empty container in the robot's room
    template: "{0} loads {2} into {1} in the {3}"
  unload:
    meaning: take the content out of a container in the robot's room and set it down there
    template: "{0} unloads {2} from {1} in the {3}"

example:
  task: >
    The robot is in the study. The study is next to the hall. The hall is next to the study.
    The locker stands in the hall. The paper is inside the locker. The locker is a container.
    The paper can be picked up. Your goal is that the locker stands in the study and the paper
    is inside the locker.
  extraction:
    objects:
      - {name: robot, type: agent}
      - {name: study, type: room}
      - {name: hall, type: room}
      - {name: locker, type: item}
      - {name: paper, type: item}
    init:
      - {predicate: agent_at, args: [robot, study]}
      - {predicate: neighbor, args: [study, hall]}
      - {predicate: neighbor, args: [hall, study]}
      - {predicate: item_at, args: [locker, hall]}
      - {predicate: item_in, args: [paper, locker]}
      - {predicate: item_loadable, args: [locker]}
      - {predicate: item_pickable, args: [paper]}
    goal:
      - {predicate: item_at, args: [locker, study]}
      - {predicate: item_in, args: [paper, locker]}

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
    # what a container holds is inside it, not lying in the room
    inside: item_in
    facts:
      - {predicate: item_accessible, accessible: true}
      # containers are carried with pick_loadable, and only when empty
      - {predicate: item_pickable, affordance: pick, not_affordance: load}
      # DELTA's office problems let the robot carry a desk, though scene graphs list no
      # affordance for it
      - {predicate: item_pickable, name: "desk(_[0-9]+)?"}
      - {predicate: item_loadable, affordance: load}
      - {predicate: item_empty, affordance: load, not_state: loaded}
