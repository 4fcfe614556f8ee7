# The IPC tsp domain (../shared/bench/ipc-classical/tsp, untyped), its drafted glossary with these
# templates reworded by hand; see hanoi.yaml.
suite: tsp
templates:
  at: ["the salesman is at {0}", "you are at {0}"]
  visited: ["{0} has been visited", "{0} is visited"]
tasks:
  - problem: p01
    style: second person
    solved: true
    text: "The objects are p1. You are at p1. Your goal is that p1 has been visited."
  - problem: p02
    style: a command
    solved: true
    text: "There are two places, p1 and p2. The salesman is at p1. Visit p1 and p2."
  - problem: p03
    style: one sentence per fact
    solved: true
    text: |
      The objects are p1, p2, p3.
      The salesman is at p1.
      p1 should be visited.
      p2 should be visited.
      p3 should be visited.
