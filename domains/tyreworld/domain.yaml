id: tyreworld
title: Tyreworld
description: >
  Replace flat tyres on the hubs of a car with intact ones. The tools (the constants wrench,
  jack and pump) and the intact tyres start in the boot, which must be opened first. Nuts are
  loosened with the wrench while the hub is on the ground, the hub is jacked up, the nuts are
  undone and the flat tyre removed; then the intact tyre is put on, the nuts done up, the hub
  lowered and the nuts tightened. Intact tyres must be inflated with the pump. At the end the
  flat tyres and the tools are back in the boot and the boot is closed. In tasks the i-th hub
  is the-hub<i>, its nut nuts<i>, its flat tyre w<i> and the intact tyre for it r<i>; the
  tools are domain constants and are never declared as objects.
planner:
  config: lama-first

types:
  obj:
    meaning: a thing the agent can carry and store, a tool, a wheel or a nut
    nouns: [object, objects, item, items]
  tool:
    meaning: one of the tools wrench, jack and pump
    nouns: [tool, tools]
  wheel:
    meaning: a tyre on its wheel, flat or intact
    nouns: [tyre, tyres, wheel, wheels, flat tyre, flat tyres, intact tyre, intact tyres]
  nut:
    meaning: the set of nuts that fastens a wheel to a hub
    nouns: [nut, nuts]
  container:
    meaning: the boot of the car, where the tools and spare tyres are kept
    nouns: [boot, boots, container, containers]
  hub:
    meaning: a wheel hub of the car
    nouns: [hub, hubs]

constants:
  wrench: the wrench, needed to loosen, tighten, undo and do up nuts
  jack: the jack, needed to lift a hub off the ground
  pump: the pump, needed to inflate a tyre

predicates:
  open:
    meaning: "{0} is open"
    templates: ["{0} is open"]
  closed:
    meaning: "{0} is closed"
    templates: ["{0} is closed"]
  have:
    meaning: "the agent is holding {0}"
    templates: ["you are holding {0}", "the agent has {0}", "{0} is in hand"]
  in:
    meaning: "{0} is stored in {1}"
    templates: ["{0} is in {1}", "{0} are in {1}"]
  loose:
    meaning: "nut {0} sits loose on hub {1}"
    templates: ["{0} is loose on {1}", "{0} are loose on {1}"]
  tight:
    meaning: "nut {0} is tightened on hub {1}"
    templates: ["{0} is tight on {1}", "{0} are tight on {1}"]
  unlocked:
    meaning: "{0} is unlocked"
    templates: ["{0} is unlocked"]
  on-ground:
    meaning: "hub {0} rests on the ground"
    templates: ["{0} is on the ground", "{0} are on the ground"]
  not-on-ground:
    meaning: "hub {0} is jacked up off the ground"
    templates: ["{0} is not on the ground", "{0} is jacked up", "{0} is off the ground"]
  inflated:
    meaning: "tyre {0} is inflated"
    templates: ["{0} is inflated", "{0} are inflated"]
  not-inflated:
    meaning: "tyre {0} still needs inflating"
    templates: ["{0} is not inflated", "{0} are not inflated"]
  fastened:
    meaning: "hub {0} has its nut done up on it"
    templates: ["{0} is fastened", "{0} are fastened"]
  unfastened:
    meaning: "hub {0} has no nut done up on it"
    templates: ["{0} is unfastened", "{0} are unfastened"]
  free:
    meaning: "hub {0} has no wheel on it"
    templates: ["{0} is free", "{0} has no wheel on it"]
  "on":
    meaning: "wheel {0} is mounted on hub {1}"
    # The goal wording of tyre-changing tasks: "replace the flat tyres with intact tyres on the
    # hubs" says where the new wheels end up.
    templates:
      - "{0} is on {1}"
      - "{0} are on {1}"
      - "replace the flat tyres with {0} on {1}"
      - "replace the flat tyre with {0} on {1}"
      - "replace the flat tyres on {1} with {0}"
      - "replace the flat tyre on {1} with {0}"
  intact:
    meaning: "tyre {0} is intact (not flat)"
    templates: ["{0} is intact"]

actions:
  open:
    meaning: open an unlocked closed container
    template: "open {0}"
  close:
    meaning: close an open container
    template: "close {0}"
  fetch:
    meaning: take something out of an open container
    template: "fetch {0} from {1}"
  put-away:
    meaning: put something held into an open container
    template: "put {0} away in {1}"
  loosen:
    meaning: loosen a tight nut with the wrench while the hub is on the ground
    template: "loosen {0} on {1}"
  tighten:
    meaning: tighten a loose nut with the wrench while the hub is on the ground
    template: "tighten {0} on {1}"
  jack-up:
    meaning: lift a hub off the ground with the jack, which stays under it
    template: "jack up {0}"
  jack-down:
    meaning: lower a hub to the ground and take the jack back
    template: "jack down {0}"
  undo:
    meaning: undo a loose nut from a raised hub with the wrench and take it
    template: "undo {0} from {1}"
  do-up:
    meaning: do up a held nut on a raised, unfastened hub with the wrench
    template: "do up {0} on {1}"
  remove-wheel:
    meaning: take a wheel off a raised, unfastened hub
    template: "remove {0} from {1}"
  put-on-wheel:
    meaning: put a held wheel on a raised, unfastened, free hub
    template: "put {0} on {1}"
  inflate:
    meaning: inflate an intact tyre with the pump
    template: "inflate {0}"

example:
  task: |
    You have a jack, a pump, a wrench, a boot, 1 hubs, 1 nuts, 1 flat tyres, and 1 intact tyres.
    The jack, pump, wrench, and intact tyres are in the boot.
    The boot is unlocked but is closed.
    The intact tyres are inflated.
    The flat tyres are on the hubs.
    The hubs are on the ground.
    The nuts are tight on the hubs.
    The hubs are fastened.
    Your goal is to replace flat tyres with intact tyres on the hubs. Intact tyres should be inflated. The nuts should be tight on the hubs. The flat tyres, wrench, jack, and pump should be in the boot. The boot should be closed.
  extraction:
    objects:
      - {name: the-hub1, type: hub}
      - {name: nuts1, type: nut}
      - {name: boot, type: container}
      - {name: r1, type: wheel}
      - {name: w1, type: wheel}
    init:
      - {predicate: in, args: [jack, boot]}
      - {predicate: in, args: [pump, boot]}
      - {predicate: in, args: [wrench, boot]}
      - {predicate: unlocked, args: [boot]}
      - {predicate: closed, args: [boot]}
      - {predicate: intact, args: [r1]}
      - {predicate: in, args: [r1, boot]}
      - {predicate: inflated, args: [r1]}
      - {predicate: "on", args: [w1, the-hub1]}
      - {predicate: on-ground, args: [the-hub1]}
      - {predicate: tight, args: [nuts1, the-hub1]}
      - {predicate: fastened, args: [the-hub1]}
    goal:
      - {predicate: "on", args: [r1, the-hub1]}
      - {predicate: inflated, args: [r1]}
      - {predicate: tight, args: [nuts1, the-hub1]}
      - {predicate: in, args: [w1, boot]}
      - {predicate: in, args: [wrench, boot]}
      - {predicate: in, args: [jack, boot]}
      - {predicate: in, args: [pump, boot]}
      - {predicate: closed, args: [boot]}
