id: pc
title: PC assembly
description: >
  A household robot with one hand gathers the parts of a computer and assembles it. It walks
  between neighbouring rooms, picks up one item at a time (only items that can be picked up
  and that it can reach) and puts items down in a room. A PC is assembled in a room where a
  mainboard, a CPU, a RAM module, an SSD, a GPU and a power supply (PSU) all lie, with the
  robot there and its hand empty. Tasks say where to bring the parts and which PC to
  assemble; the map, where each part lies and what it affords usually come from the robot's
  scene graph.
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
    meaning: a thing in the home, such as a PC part
    nouns: [item, items, part, parts, object, objects]
  pc:
    meaning: a personal computer to be assembled from its parts
    nouns: [pc, pcs, computer, computers]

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
  item_is_mainboard:
    meaning: "{0} is a mainboard"
    templates: ["{0} is a mainboard", "{0} is a motherboard"]
  item_is_cpu:
    meaning: "{0} is a CPU"
    templates: ["{0} is a cpu", "{0} is a processor"]
  item_is_ram:
    meaning: "{0} is a RAM module"
    templates: ["{0} is a ram module", "{0} is memory"]
  item_is_ssd:
    meaning: "{0} is an SSD"
    templates: ["{0} is an ssd", "{0} is a solid state drive"]
  item_is_gpu:
    meaning: "{0} is a GPU"
    templates: ["{0} is a gpu", "{0} is a graphics card"]
  item_is_psu:
    meaning: "{0} is a power supply unit"
    templates: ["{0} is a psu", "{0} is a power supply"]
  pc_assembled:
    meaning: "PC {0} has been assembled"
    templates: ["{0} is assembled", "{0} has been assembled"]
    negated_templates: ["{0} is not assembled"]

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
  assemble:
    meaning: build a PC from the six parts lying in the robot's room
    template: "{0} assembles {8} in the {1} from {2}, {3}, {4}, {5}, {6} and {7}"

example:
  task: >
    The robot is in the study. The study is next to the hall. The hall is next to the study.
    The mainboard lies in the study. The cpu lies in the study. The ram lies in the study.
    The ssd lies in the study. The psu lies in the study. The gpu lies in the hall.
    The mainboard can be picked up. The cpu can be picked up. The ram can be picked up.
    The ssd can be picked up. The gpu can be picked up. The psu can be picked up.
    The mainboard is accessible. The cpu is accessible. The ram is accessible.
    The ssd is accessible. The gpu is accessible. The psu is accessible.
    The mainboard is a mainboard. The cpu is a cpu. The ram is a ram module.
    The ssd is an ssd. The gpu is a gpu. The psu is a psu.
    Your goal is that my_pc is assembled.
  extraction:
    objects:
      - {name: robot, type: agent}
      - {name: study, type: room}
      - {name: hall, type: room}
      - {name: mainboard, type: item}
      - {name: cpu, type: item}
      - {name: ram, type: item}
      - {name: ssd, type: item}
      - {name: gpu, type: item}
      - {name: psu, type: item}
      - {name: my_pc, type: pc}
    init:
      - {predicate: agent_at, args: [robot, study]}
      - {predicate: neighbor, args: [study, hall]}
      - {predicate: neighbor, args: [hall, study]}
      - {predicate: item_at, args: [mainboard, study]}
      - {predicate: item_at, args: [cpu, study]}
      - {predicate: item_at, args: [ram, study]}
      - {predicate: item_at, args: [ssd, study]}
      - {predicate: item_at, args: [psu, study]}
      - {predicate: item_at, args: [gpu, hall]}
      - {predicate: item_pickable, args: [mainboard]}
      - {predicate: item_pickable, args: [cpu]}
      - {predicate: item_pickable, args: [ram]}
      - {predicate: item_pickable, args: [ssd]}
      - {predicate: item_pickable, args: [gpu]}
      - {predicate: item_pickable, args: [psu]}
      - {predicate: item_accessible, args: [mainboard]}
      - {predicate: item_accessible, args: [cpu]}
      - {predicate: item_accessible, args: [ram]}
      - {predicate: item_accessible, args: [ssd]}
      - {predicate: item_accessible, args: [gpu]}
      - {predicate: item_accessible, args: [psu]}
      - {predicate: item_is_mainboard, args: [mainboard]}
      - {predicate: item_is_cpu, args: [cpu]}
      - {predicate: item_is_ram, args: [ram]}
      - {predicate: item_is_ssd, args: [ssd]}
      - {predicate: item_is_gpu, args: [gpu]}
      - {predicate: item_is_psu, args: [psu]}
    goal:
      - {predicate: pc_assembled, args: [my_pc]}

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
      - {predicate: item_is_mainboard, name: "mainboard(_[0-9]+)?", keep: true}
      - {predicate: item_is_cpu, name: "cpu(_[0-9]+)?", keep: true}
      - {predicate: item_is_ram, name: "ram(_[0-9]+)?", keep: true}
      - {predicate: item_is_ssd, name: "ssd(_[0-9]+)?", keep: true}
      - {predicate: item_is_gpu, name: "gpu(_[0-9]+)?", keep: true}
      - {predicate: item_is_psu, name: "psu(_[0-9]+)?", keep: true}
