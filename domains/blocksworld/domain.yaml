id: blocksworld
title: Blocksworld
description: >
  A single robot arm rearranges blocks. Each block rests either on the table or on exactly one
  other block; the arm can hold one block at a time and can only lift a block that has nothing on
  it. A task gives the towers as they stand and the towers wanted.
aliases: [blocksworld-4ops]
# How the dashboard draws a state (domains/README.md, "picture").
picture: blocks
planner:
  config: lama-first

# The PDDL is untyped (the IPC problems declare untyped objects), so there is no type to gloss:
# blocks are plain objects, recognised from the facts that mention them.
types: {}

predicates:
  "on":
    meaning: "{0} sits directly on top of {1}"
    templates:
      - "{0} is on top of {1}"
      - "{0} is stacked on top of {1}"
      - "{0} is stacked on {1}"
      - "{0} sits on top of {1}"
      - "{0} is on {1}"
      - "{0} sits on {1}"
      - "put {0} on top of {1}"
      - "put {0} on {1}"
      - "stack {0} on top of {1}"
      - "stack {0} on {1}"
      - "move {0} onto {1}"
      - "move {0} on top of {1}"
  on-table:
    meaning: "{0} sits directly on the table"
    templates:
      - "{0} is on the table"
      - "{0} sits on the table"
      - "{0} is on top of the table"
      - "put {0} on the table"
      - "move {0} to the table"
  clear:
    meaning: "nothing is on top of {0} and the arm is not holding it"
    templates:
      - "{0} is clear"
      - "nothing is on top of {0}"
      - "nothing is on {0}"
      - "{0} has nothing on top of it"
    negated_templates:
      - "{0} is not clear"
      - "something is on top of {0}"
  holding:
    meaning: "the arm is holding {0}"
    templates:
      - "you are holding {0}"
      - "your arm is holding {0}"
      - "the arm is holding {0}"
      - "{0} is in your arm"
      - "{0} is in the arm"
      - "{0} is held"
  arm-empty:
    meaning: the arm is holding nothing
    templates:
      - "your arm is empty"
      - "the arm is empty"
      - "your hand is empty"
      - "the hand is empty"
      - "the arm holds nothing"
      - "your arm holds nothing"
      - "the hand holds nothing"
      - "your hand holds nothing"
    negated_templates:
      - "your arm is not empty"
      - "the arm is not empty"

actions:
  pickup:
    meaning: lift a clear block from the table with the empty arm
    template: "pick up {0} from the table"
  putdown:
    meaning: put the held block down on the table
    template: "put {0} down on the table"
  stack:
    meaning: put the held block on top of a clear block
    template: "stack {0} on top of {1}"
  unstack:
    meaning: lift a clear block off the block it sits on
    template: "unstack {0} from {1}"

example:
  task: |
    You have 4 blocks.
    b1 is on top of b2.
    b2 is on the table.
    b3 is on top of b4.
    b4 is on the table.
    b1 is clear.
    b3 is clear.
    Your arm is empty.
    Your goal is to move the blocks.
    b2 should be on top of b3.
    b4 should be on top of b1.
  extraction:
    objects:
      - {name: b1, type: object}
      - {name: b2, type: object}
      - {name: b3, type: object}
      - {name: b4, type: object}
    init:
      - {predicate: "on", args: [b1, b2]}
      - {predicate: on-table, args: [b2]}
      - {predicate: "on", args: [b3, b4]}
      - {predicate: on-table, args: [b4]}
      - {predicate: clear, args: [b1]}
      - {predicate: clear, args: [b3]}
      - {predicate: arm-empty, args: []}
    goal:
      - {predicate: "on", args: [b2, b3]}
      - {predicate: "on", args: [b4, b1]}
