# The IPC miconic domain (../shared/bench/ipc-classical/miconic, untyped: floors and passengers
# are static predicates), its drafted glossary with these templates reworded by hand; see
# hanoi.yaml for the format.
suite: miconic
templates:
  passenger: ["{0} is a passenger", "{0} are passengers"]
  floor: ["{0} is a floor", "{0} are floors"]
  above: ["{1} is above {0}", "{0} is below {1}"]
  origin: ["{0} is waiting at {1}", "{0} starts at {1}"]
  destin: ["{0} wants to go to {1}", "the destination of {0} is {1}"]
  boarded: ["{0} is in the lift"]
  served: ["{0} is served", "{0} has been served"]
  lift-at: ["the lift is at {0}", "the elevator is at {0}"]
tasks:
  - problem: p01
    style: one sentence per fact
    solved: true
    text: |
      p0 is a passenger.
      f0 is a floor.
      f1 is a floor.
      f1 is above f0.
      p0 is waiting at f1.
      p0 wants to go to f0.
      The elevator is at f0.
      Goal: p0 has been served.
  - problem: p02
    style: lists and an attribute worded with "has a ... of"
    solved: true
    text: |
      f0 and f1 are floors and p0 is a passenger. f0 is below f1. p0 starts at f1 and has a
      destination of f0. The lift is at f0. In the end p0 should be served.
  - problem: p03
    style: the objects listed first, a possessive
    solved: true
    text: |
      The objects are p0, f0 and f1. p0 is a passenger; f0 and f1 are floors. f1 is above f0.
      p0 is waiting at f0. p0's destination is f1. The lift is at f0.
      Your goal is that p0 is served.
