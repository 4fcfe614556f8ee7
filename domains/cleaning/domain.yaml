id: cleaning
aliases: [clean]
title: House cleaning
description: >
  A household robot with one hand cleans the home. It walks between neighbouring rooms, picks
  up one item at a time (only items that can be picked up and that it can reach) and puts
  items down. It throws rubbish into a rubbish bin in its room, mops the floor of its room
  with a clean mop it carries (the mop gets dirty), and rinses a dirty mop in a sink in its
  room, which leaves the clean mop there. Throwing away, mopping and rinsing use up the
  battery's full charge; the robot recharges at a robot hub in its room with its hand empty.
  Tasks name the rubbish to throw away and the floors to mop; the map, where each item lies
  and what it affords usually come from the robot's scene graph, and the robot starts with a
  full battery.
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
    meaning: a thing in the home, such as rubbish, a mop, a sink, a rubbish bin or a robot hub
    nouns: [item, items, object, objects, thing, things]

predicates:
  agent_at:
    meaning: "robot {0} is in room {1}"
    templates: ["{0} is in the {1}", "{0} is at the {1}"]
  item_at:
    meaning: "item {0} lies in room {1}"
    templates: ["{0} lies in the {1}", "{0} can be found in the {1}"]
  item_pickable:
    meaning: "{0} can be picked up and carried"
    templates: ["{0} can be picked up", "{0} is pickable"]
  item_accessible:
    meaning: "the robot can reach {0}"
    templates: ["{0} is accessible", "{0} can be reached"]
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
  item_is_mop:
    meaning: "{0} is a mop"
    templates: ["{0} is a mop"]
  item_is_sink:
    meaning: "{0} is a sink"
    templates: ["{0} is a sink"]
  item_is_rubbish_bin:
    meaning: "{0} is a rubbish bin"
    templates: ["{0} is a rubbish bin", "{0} is a trash can"]
  item_is_robot_hub:
    meaning: "{0} is a robot hub where the robot charges"
    templates: ["{0} is a robot hub", "{0} is a charging station"]
  item_disposed:
    meaning: "{0} has been thrown away"
    templates: ["{0} is disposed", "{0} has been thrown away"]
    negated_templates: ["{0} is not disposed"]
  floor_clean:
    meaning: "the floor of room {0} is clean"
    templates: ["the floor of the {0} is clean", "the {0} floor is clean"]
    negated_templates: ["the floor of the {0} is dirty", "the {0} floor is dirty"]
  mop_clean:
    meaning: "mop {0} is clean"
    templates: ["{0} is clean", "the mop {0} is clean"]
    negated_templates: ["{0} is dirty"]
  battery_full:
    meaning: "the battery of robot {0} is full"
    templates: ["the battery of {0} is full", "{0} has a full battery"]
    negated_templates: ["the battery of {0} is not full", "the battery of {0} is low"]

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
  dispose:
    meaning: throw the carried item into a rubbish bin in the robot's room
    template: "{0} throws {1} into {2} in the {3}"
  mop_floor:
    meaning: mop the floor of the robot's room with the carried clean mop
    template: "{0} mops the floor of the {2} with {1}"
  clean_mop:
    meaning: rinse the carried dirty mop in a sink in the robot's room and leave it there
    template: "{0} rinses {1} in {2} in the {3}"
  charge:
    meaning: recharge the battery at a robot hub in the robot's room
    template: "{0} charges at {1} in the {2}"

example:
  task: >
    The robot is in the kitchen. The kitchen is next to the hall. The hall is next to the
    kitchen. The banana_peel lies in the hall. The bin lies in the kitchen. The banana_peel
    can be picked up. The banana_peel is accessible. The bin is a rubbish bin. The robot has a
    full battery. Your goal is that the banana_peel is disposed.
  extraction:
    objects:
      - {name: robot, type: agent}
      - {name: kitchen, type: room}
      - {name: hall, type: room}
      - {name: banana_peel, type: item}
      - {name: bin, type: item}
    init:
      - {predicate: agent_at, args: [robot, kitchen]}
      - {predicate: neighbor, args: [kitchen, hall]}
      - {predicate: neighbor, args: [hall, kitchen]}
      - {predicate: item_at, args: [banana_peel, hall]}
      - {predicate: item_at, args: [bin, kitchen]}
      - {predicate: item_pickable, args: [banana_peel]}
      - {predicate: item_accessible, args: [banana_peel]}
      - {predicate: item_is_rubbish_bin, args: [bin]}
      - {predicate: battery_full, args: [robot]}
    goal:
      - {predicate: item_disposed, args: [banana_peel]}

scene_graph:
  rooms:
    type: room
    neighbor: neighbor
  agent:
    name: robot
    type: agent
    at: agent_at
    default_room: living_room
    # DELTA's problems give the robot a full battery whatever state the graph reports
    # ("hand-free" or "battery-full"): the robot starts charged.
    facts: [battery_full]
  items:
    type: item
    at: item_at
    facts:
      - {predicate: item_accessible, accessible: true}
      - {predicate: item_pickable, affordance: pick}
      - {predicate: mop_clean, name: "mop(_[0-9]+)?", state: clean}
      - {predicate: item_is_mop, name: "mop(_[0-9]+)?", affordance: mop_floor, keep: true}
      # a sink serves only where the graph says it can rinse a mop (a sink the robot cannot
      # reach has no clean_mop affordance)
      - {predicate: item_is_sink, name: "sink(_[0-9]+)?", affordance: clean_mop, keep: true}
      - {predicate: item_is_rubbish_bin, name: "rubbish_bin(_[0-9]+)?", affordance: dispose,
         keep: true}
      - {predicate: item_is_robot_hub, name: "robot_hub(_[0-9]+)?", affordance: charge,
         keep: true}
