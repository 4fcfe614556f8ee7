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
  - id: plain-unseen-3x2
    solved: true
    text: |
      You have 6 depot storeareas, 2 container storeareas, 2 hoists, 2 crates, 1 container0, 1 depot48, 1 loadarea.
      Depot storeareas are: depot48-1-1 depot48-1-2 depot48-2-1 depot48-2-2 depot48-3-1 depot48-3-2
      Container storeareas are: container-0-0 container-0-1
      Here is a map of depot storeareas:

      depot48-1-1 depot48-1-2
      depot48-2-1 depot48-2-2
      depot48-3-1 depot48-3-2

      According to the map, adjacent depot storeareas are connected.
      All depot storeareas are in depot48.
      crate1 is on container-0-1.
      crate0 is on container-0-0.
      All crates and container storeareas are in container0.
      All container storeareas are connected to loadarea.
      depot48-3-2 and loadarea are connected.
      depot48-2-2 depot48-1-2 depot48-3-2 depot48-2-1 are clear.
      hoist1 is in depot48-3-1
      hoist0 is in depot48-1-1
      All hoists are available.
      Your goal is to move all crates to depot48.
    objects: [container0 - container, crate0 - crate, crate1 - crate, depot48 - depot, hoist0 - hoist,
              hoist1 - hoist, container-0-0 - storearea, container-0-1 - storearea, depot48-1-1 - storearea,
              depot48-1-2 - storearea, depot48-2-1 - storearea, depot48-2-2 - storearea,
              depot48-3-1 - storearea, depot48-3-2 - storearea, loadarea - transitarea]
    init: ["(at hoist0 depot48-1-1)", "(at hoist1 depot48-3-1)", "(available hoist0)", "(available hoist1)",
           "(clear depot48-1-2)", "(clear depot48-2-1)", "(clear depot48-2-2)", "(clear depot48-3-2)",
           "(connected container-0-0 loadarea)", "(connected container-0-1 loadarea)",
           "(connected depot48-1-1 depot48-1-2)", "(connected depot48-1-1 depot48-2-1)",
           "(connected depot48-1-2 depot48-1-1)", "(connected depot48-1-2 depot48-2-2)",
           "(connected depot48-2-1 depot48-1-1)", "(connected depot48-2-1 depot48-2-2)",
           "(connected depot48-2-1 depot48-3-1)", "(connected depot48-2-2 depot48-1-2)",
           "(connected depot48-2-2 depot48-2-1)", "(connected depot48-2-2 depot48-3-2)",
           "(connected depot48-3-1 depot48-2-1)", "(connected depot48-3-1 depot48-3-2)",
           "(connected depot48-3-2 depot48-2-2)", "(connected depot48-3-2 depot48-3-1)",
           "(connected depot48-3-2 loadarea)", "(connected loadarea container-0-0)",
           "(connected loadarea container-0-1)", "(connected loadarea depot48-3-2)",
           "(in container-0-0 container0)", "(in container-0-1 container0)", "(in crate0 container0)",
           "(in crate1 container0)", "(in depot48-1-1 depot48)", "(in depot48-1-2 depot48)",
           "(in depot48-2-1 depot48)", "(in depot48-2-2 depot48)", "(in depot48-3-1 depot48)",
           "(in depot48-3-2 depot48)", "(on crate0 container-0-0)", "(on crate1 container-0-1)"]
    goal: ["(in crate0 depot48)", "(in crate1 depot48)"]
  - id: plain-unseen-1x5
    solved: true
    text: |
      You have 5 depot storeareas, 3 container storeareas, 1 hoists, 3 crates, 1 container0, 1 depot48, 1 loadarea.
      Depot storeareas are: depot48-1-1 depot48-1-2 depot48-1-3 depot48-1-4 depot48-1-5
      Container storeareas are: container-0-0 container-0-1 container-0-2
      Here is a map of depot storeareas:

      depot48-1-1 depot48-1-2 depot48-1-3 depot48-1-4 depot48-1-5

      According to the map, adjacent depot storeareas are connected.
      All depot storeareas are in depot48.
      crate2 is on container-0-2.
      crate0 is on container-0-0.
      crate1 is on container-0-1.
      All crates and container storeareas are in container0.
      All container storeareas are connected to loadarea.
      depot48-1-5 and loadarea are connected.
      depot48-1-1 depot48-1-5 depot48-1-2 depot48-1-4 are clear.
      hoist0 is in depot48-1-3
      All hoists are available.
      Your goal is to move all crates to depot48.
    objects: [container0 - container, crate0 - crate, crate1 - crate, crate2 - crate, depot48 - depot,
              hoist0 - hoist, container-0-0 - storearea, container-0-1 - storearea, container-0-2 - storearea,
              depot48-1-1 - storearea, depot48-1-2 - storearea, depot48-1-3 - storearea,
              depot48-1-4 - storearea, depot48-1-5 - storearea, loadarea - transitarea]
    init: ["(at hoist0 depot48-1-3)", "(available hoist0)", "(clear depot48-1-1)", "(clear depot48-1-2)",
           "(clear depot48-1-4)", "(clear depot48-1-5)", "(connected container-0-0 loadarea)",
           "(connected container-0-1 loadarea)", "(connected container-0-2 loadarea)",
           "(connected depot48-1-1 depot48-1-2)", "(connected depot48-1-2 depot48-1-1)",
           "(connected depot48-1-2 depot48-1-3)", "(connected depot48-1-3 depot48-1-2)",
           "(connected depot48-1-3 depot48-1-4)", "(connected depot48-1-4 depot48-1-3)",
           "(connected depot48-1-4 depot48-1-5)", "(connected depot48-1-5 depot48-1-4)",
           "(connected depot48-1-5 loadarea)", "(connected loadarea container-0-0)",
           "(connected loadarea container-0-1)", "(connected loadarea container-0-2)",
           "(connected loadarea depot48-1-5)", "(in container-0-0 container0)",
           "(in container-0-1 container0)", "(in container-0-2 container0)", "(in crate0 container0)",
           "(in crate1 container0)", "(in crate2 container0)", "(in depot48-1-1 depot48)",
           "(in depot48-1-2 depot48)", "(in depot48-1-3 depot48)", "(in depot48-1-4 depot48)",
           "(in depot48-1-5 depot48)", "(on crate0 container-0-0)", "(on crate1 container-0-1)",
           "(on crate2 container-0-2)"]
    goal: ["(in crate0 depot48)", "(in crate1 depot48)", "(in crate2 depot48)"]
