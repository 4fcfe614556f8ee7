id: storage
title: Storage
description: >
  Hoists move crates out of containers into a depot. Containers and depots are divided into
  store areas; a store area holds one crate or one hoist at a time and is clear when it holds
  neither. Hoists drive between connected store areas, or through a transit area (the load
  area) that connects the container's store areas with the depot's entrance. A hoist lifts a
  crate from, or drops it onto, a store area connected to the area it stands in; the crate
  then counts as in that store area's place. In tasks, store areas shown next to each other
  on the depot map are connected both ways, a stated connection holds in both directions,
  and crates and container store areas are in the container.
planner:
  config: lama-first
aliases: [storage-propositional]

types:
  hoist:
    meaning: a mobile crane that carries one crate at a time
    nouns: [hoist, hoists]
  surface:
    meaning: something a crate can rest on, an area or another crate
    nouns: [surface, surfaces]
  place:
    meaning: a container or a depot, made up of store areas
    nouns: [place, places]
  area:
    meaning: a spot a hoist can stand in, a store area or a transit area
    nouns: [area, areas]
  container:
    meaning: the container the crates arrive in, e.g. container0
    nouns: [container, containers]
  depot:
    meaning: the depot the crates must be stored in, e.g. depot48
    nouns: [depot, depots]
  storearea:
    meaning: a store area of a container or a depot that holds one crate or one hoist
    nouns: [storearea, storeareas, store area, store areas, depot storearea, depot storeareas,
            container storearea, container storeareas]
  transitarea:
    meaning: a transit area, such as the load area, with room for any number of hoists
    nouns: [transitarea, transitareas, loadarea, loadareas, transit area, load area]
  crate:
    meaning: a crate to be moved
    nouns: [crate, crates]

predicates:
  clear:
    meaning: "store area {0} holds neither a crate nor a hoist"
    templates: ["{0} is clear", "{0} are clear"]
  in:
    meaning: "store area or crate {0} belongs to place {1}"
    # "is in" is also how the texts place a hoist in an area (`at`); the argument types
    # (a hoist and an area there) tell the two apart.
    # "move all crates to depot48" is how goals are worded: where the crates end up.
    templates: ["{0} is in {1}", "{0} are in {1}", "move {0} to {1}"]
  available:
    meaning: "hoist {0} is free to lift a crate"
    templates: ["{0} is available", "{0} are available"]
  lifting:
    meaning: "hoist {0} is carrying crate {1}"
    templates: ["{0} is lifting {1}", "{0} is carrying {1}"]
  at:
    meaning: "hoist {0} stands in area {1}"
    templates: ["{0} is in {1}", "{0} is at {1}"]
  "on":
    meaning: "crate {0} rests on store area {1}"
    templates: ["{0} is on {1}"]
  connected:
    meaning: "a hoist can pass from area {0} to area {1}"
    # Connections are symmetric in the tasks: each phrase is listed with its slots in both
    # orders (every matching template contributes its fact).
    templates:
      - "{0} and {1} are connected"
      - "{1} and {0} are connected"
      - "{0} is connected to {1}"
      - "{1} is connected to {0}"
      - "{0} are connected to {1}"
      - "{1} are connected to {0}"
  compatible:
    meaning: "crates {0} and {1} may be stacked (part of the IPC vocabulary; no action uses it)"
    templates: ["{0} is compatible with {1}"]

actions:
  lift:
    meaning: a hoist lifts a crate from a store area connected to the area it stands in
    template: "{0} in {3} lifts {1} from {2} in {4}"
  drop:
    meaning: a hoist drops its crate onto a clear store area connected to the area it stands in
    template: "{0} in {3} drops {1} onto {2} in {4}"
  move:
    meaning: a hoist drives between two connected store areas
    template: "{0} moves from {1} to {2}"
  go-out:
    meaning: a hoist drives from a store area out to a transit area
    template: "{0} goes out from {1} to {2}"
  go-in:
    meaning: a hoist drives from a transit area into a clear store area
    template: "{0} goes in from {1} to {2}"

example:
  task: |
    You have 3 depot storeareas, 1 container storeareas, 1 hoists, 1 crates, 1 container0, 1 depot48, 1 loadarea.
    Depot storeareas are: depot48-1-1 depot48-1-2 depot48-1-3
    Container storeareas are: container-0-0
    Here is a map of depot storeareas:

    depot48-1-1 depot48-1-2 depot48-1-3

    According to the map, adjacent depot storeareas are connected.
    All depot storeareas are in depot48.
    crate0 is on container-0-0.
    All crates and container storeareas are in container0.
    All container storeareas are connected to loadarea.
    depot48-1-2 and loadarea are connected.
    depot48-1-2 depot48-1-3 are clear.
    hoist0 is in depot48-1-1
    All hoists are available.
    Your goal is to move all crates to depot48.
  extraction:
    objects:
      - {name: depot48-1-1, type: storearea}
      - {name: depot48-1-2, type: storearea}
      - {name: depot48-1-3, type: storearea}
      - {name: container-0-0, type: storearea}
      - {name: hoist0, type: hoist}
      - {name: crate0, type: crate}
      - {name: container0, type: container}
      - {name: depot48, type: depot}
      - {name: loadarea, type: transitarea}
    init:
      - {predicate: connected, args: [depot48-1-1, depot48-1-2]}
      - {predicate: connected, args: [depot48-1-2, depot48-1-1]}
      - {predicate: connected, args: [depot48-1-2, depot48-1-3]}
      - {predicate: connected, args: [depot48-1-3, depot48-1-2]}
      - {predicate: in, args: [depot48-1-1, depot48]}
      - {predicate: in, args: [depot48-1-2, depot48]}
      - {predicate: in, args: [depot48-1-3, depot48]}
      - {predicate: "on", args: [crate0, container-0-0]}
      - {predicate: in, args: [crate0, container0]}
      - {predicate: in, args: [container-0-0, container0]}
      - {predicate: connected, args: [container-0-0, loadarea]}
      - {predicate: connected, args: [loadarea, container-0-0]}
      - {predicate: connected, args: [depot48-1-2, loadarea]}
      - {predicate: connected, args: [loadarea, depot48-1-2]}
      - {predicate: clear, args: [depot48-1-2]}
      - {predicate: clear, args: [depot48-1-3]}
      - {predicate: at, args: [hoist0, depot48-1-1]}
      - {predicate: available, args: [hoist0]}
    goal:
      - {predicate: in, args: [crate0, depot48]}

# The depot map: store areas drawn next to each other (in a row or a column) are connected
# both ways, where the text says so ("adjacent depot storeareas are connected").
layout:
  stated_by: "adjacent depot storeareas are connected"
  right: "{0} and {1} are connected"
  below: "{0} and {1} are connected"
