domain: storage
tasks:
  - id: plain-unseen-grid
    solved: true
    text: |
      You have 4 depot storeareas, 1 container storeareas, 1 hoists, 1 crates, 1 container0, 1 depot48, 1 loadarea.
      Depot storeareas are: depot48-1-1 depot48-1-2 depot48-2-1 depot48-2-2
      Container storeareas are: container-0-0
      Here is a map of depot storeareas:

      depot48-1-1 depot48-1-2
      depot48-2-1 depot48-2-2

      According to the map, adjacent depot storeareas are connected.
      All depot storeareas are in depot48.
      crate0 is on container-0-0.
      All crates and container storeareas are in container0.
      All container storeareas are connected to loadarea.
      depot48-1-2 and loadarea are connected.
      depot48-1-2 depot48-2-1 depot48-2-2 are clear.
      hoist0 is in depot48-1-1
      All hoists are available.
      Your goal is to move all crates to depot48.
    objects: [depot48-1-1 - storearea, depot48-1-2 - storearea, depot48-2-1 - storearea,
              depot48-2-2 - storearea, container-0-0 - storearea, hoist0 - hoist, crate0 - crate,
              container0 - container, depot48 - depot, loadarea - transitarea]
    init: ["(connected depot48-1-1 depot48-1-2)", "(connected depot48-1-2 depot48-1-1)",
           "(connected depot48-1-1 depot48-2-1)", "(connected depot48-2-1 depot48-1-1)",
           "(connected depot48-1-2 depot48-2-2)", "(connected depot48-2-2 depot48-1-2)",
           "(connected depot48-2-1 depot48-2-2)", "(connected depot48-2-2 depot48-2-1)",
           "(in depot48-1-1 depot48)", "(in depot48-1-2 depot48)", "(in depot48-2-1 depot48)",
           "(in depot48-2-2 depot48)", "(on crate0 container-0-0)", "(in crate0 container0)",
           "(in container-0-0 container0)", "(connected container-0-0 loadarea)",
           "(connected loadarea container-0-0)", "(connected depot48-1-2 loadarea)",
           "(connected loadarea depot48-1-2)", "(clear depot48-1-2)", "(clear depot48-2-1)",
           "(clear depot48-2-2)", "(at hoist0 depot48-1-1)", "(available hoist0)"]
    goal: ["(in crate0 depot48)"]
  - id: map-not-stated
    solved: true
    # The map alone says nothing: without "adjacent ... are connected" no connection is read.
    text: |
      You have 2 depot storeareas, 1 container storeareas, 1 hoists, 1 crates, 1 container0, 1 depot48, 1 loadarea.
      Depot storeareas are: depot48-1-1 depot48-1-2
      Container storeareas are: container-0-0
      Here is a map of depot storeareas:

      depot48-1-1 depot48-1-2

      All depot storeareas are in depot48.
      crate0 is on container-0-0.
      All crates and container storeareas are in container0.
      All container storeareas are connected to loadarea.
      depot48-1-2 and loadarea are connected.
      depot48-1-2 is clear.
      hoist0 is in depot48-1-1
      All hoists are available.
      Your goal is to move all crates to depot48.
    objects: [depot48-1-1 - storearea, depot48-1-2 - storearea, container-0-0 - storearea,
              hoist0 - hoist, crate0 - crate, container0 - container, depot48 - depot,
              loadarea - transitarea]
    init: ["(in depot48-1-1 depot48)", "(in depot48-1-2 depot48)", "(on crate0 container-0-0)",
           "(in crate0 container0)", "(in container-0-0 container0)",
           "(connected container-0-0 loadarea)", "(connected loadarea container-0-0)",
           "(connected depot48-1-2 loadarea)", "(connected loadarea depot48-1-2)",
           "(clear depot48-1-2)", "(at hoist0 depot48-1-1)", "(available hoist0)"]
    goal: ["(in crate0 depot48)"]
