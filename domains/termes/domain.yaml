id: termes
title: Termes
description: >
  A single robot builds towers of blocks on a grid of positions named pos-R-C. Each position
  has a height in blocks; heights are the objects n0, n1, n2, ... up to the maximum height.
  The robot moves to a neighbouring position of the same height, or climbs one block up or
  down. It takes new blocks at the depot and can give blocks back there, carries at most one
  block, and places or removes a block on a neighbouring position that is level with (place)
  or one block above (remove) its own. Nothing is built on the depot. In tasks every position
  starts at height n0, positions are neighbours of the positions directly above, below, left
  and right of them, the goal heights not named are n0, and the robot must not hold a block
  at the end.
planner:
  config: lama-first

types:
  numb:
    meaning: a height in blocks; n0 is ground level, nK is K blocks high
    nouns: [height, heights, number, numbers]
    numerals: "n{}"
    up_to: ["the maximum height of blocks is {}", "the maximum height is {}"]
    chain: "{1} is one block higher than {0}"
  position:
    meaning: a cell of the grid, named pos-R-C for row R and column C
    nouns: [position, positions, cell, cells]

predicates:
  height:
    meaning: "the tower at {0} is {1} blocks high"
    # Texts give the number ("is 3"); the argument is the height object of that number (n3).
    templates: ["the height at {0} is {1}", "the height of {0} is {1}"]
  at:
    meaning: "the robot stands at {0}"
    templates: ["the robot is at {0}"]
  has-block:
    meaning: the robot is carrying a block
    templates: ["the robot has a block", "the robot is carrying a block"]
    negated_templates:
      - "you cannot have an unplaced block at the end"
      - "the robot does not have a block"
      - "the robot has no block"
  succ:
    meaning: "height {0} is one block more than height {1}"
    templates: ["{0} is one block higher than {1}", "{0} is the successor of {1}"]
  neighbor:
    meaning: "position {1} is next to position {0}"
    templates: ["{0} is a neighbor of {1}", "{0} is next to {1}"]
  is-depot:
    meaning: "position {0} is the depot where blocks are created and destroyed"
    templates: ["the depot for new blocks is at {0}", "the depot is at {0}", "{0} is the depot"]

actions:
  move:
    meaning: step to a neighbouring position of the same height
    template: "move from {0} to {1} at height {2}"
  move-up:
    meaning: climb onto a neighbouring position one block higher
    template: "move up from {0} at height {1} to {2} at height {3}"
  move-down:
    meaning: climb down onto a neighbouring position one block lower
    template: "move down from {0} at height {1} to {2} at height {3}"
  place-block:
    meaning: put the carried block on a neighbouring position level with the robot's
    template: "from {0}, place a block on {1}, raising it from {2} to {3}"
  remove-block:
    meaning: take the top block off a neighbouring position one block above the robot's
    template: "from {0}, remove a block from {1}, lowering it from {2} to {3}"
  create-block:
    meaning: take a new block at the depot
    template: "create a block at the depot {0}"
  destroy-block:
    meaning: give the carried block back at the depot
    template: "destroy a block at the depot {0}"

example:
  task: |
    The robot is on a grid with 2 rows and 3 columns.
    pos-0-0 pos-0-1 pos-0-2
    pos-1-0 pos-1-1 pos-1-2
    The robot is at pos-0-0.
    The depot for new blocks is at pos-0-0.
    The maximum height of blocks is 2.
    Your goal is to build blocks so that the height at pos-1-1 is 2.
    You cannot have an unplaced block at the end.
  extraction:
    objects:
      - {name: n0, type: numb}
      - {name: n1, type: numb}
      - {name: n2, type: numb}
      - {name: pos-0-0, type: position}
      - {name: pos-0-1, type: position}
      - {name: pos-0-2, type: position}
      - {name: pos-1-0, type: position}
      - {name: pos-1-1, type: position}
      - {name: pos-1-2, type: position}
    init:
      - {predicate: height, args: [pos-0-0, n0]}
      - {predicate: height, args: [pos-0-1, n0]}
      - {predicate: height, args: [pos-0-2, n0]}
      - {predicate: height, args: [pos-1-0, n0]}
      - {predicate: height, args: [pos-1-1, n0]}
      - {predicate: height, args: [pos-1-2, n0]}
      - {predicate: at, args: [pos-0-0]}
      - {predicate: succ, args: [n1, n0]}
      - {predicate: succ, args: [n2, n1]}
      - {predicate: neighbor, args: [pos-0-0, pos-1-0]}
      - {predicate: neighbor, args: [pos-0-0, pos-0-1]}
      - {predicate: neighbor, args: [pos-0-1, pos-1-1]}
      - {predicate: neighbor, args: [pos-0-1, pos-0-0]}
      - {predicate: neighbor, args: [pos-0-1, pos-0-2]}
      - {predicate: neighbor, args: [pos-0-2, pos-1-2]}
      - {predicate: neighbor, args: [pos-0-2, pos-0-1]}
      - {predicate: neighbor, args: [pos-1-0, pos-0-0]}
      - {predicate: neighbor, args: [pos-1-0, pos-1-1]}
      - {predicate: neighbor, args: [pos-1-1, pos-0-1]}
      - {predicate: neighbor, args: [pos-1-1, pos-1-0]}
      - {predicate: neighbor, args: [pos-1-1, pos-1-2]}
      - {predicate: neighbor, args: [pos-1-2, pos-0-2]}
      - {predicate: neighbor, args: [pos-1-2, pos-1-1]}
      - {predicate: is-depot, args: [pos-0-0]}
    goal:
      - {predicate: height, args: [pos-0-0, n0]}
      - {predicate: height, args: [pos-0-1, n0]}
      - {predicate: height, args: [pos-0-2, n0]}
      - {predicate: height, args: [pos-1-0, n0]}
      - {predicate: height, args: [pos-1-1, n2]}
      - {predicate: height, args: [pos-1-2, n0]}
      - {predicate: has-block, args: [], negated: true}

# Every position starts at ground level; a goal height the text does not name is ground level.
defaults:
  init: ["the height at every position is 0"]
  goal: ["the height at every position is 0"]

# The grid as tasks draw it, one row a line: positions drawn side by side or one above the
# other are neighbours, both ways.
layout:
  sized_by: "the robot is on a grid with {rows} rows and {columns} columns"
  right: ["{0} is a neighbor of {1}", "{1} is a neighbor of {0}"]
  below: ["{0} is a neighbor of {1}", "{1} is a neighbor of {0}"]
