id: floortile
title: Floortile
description: >
  Robots paint a grid of floor tiles in a pattern of colours. Tiles are named tile_R-C (row R,
  column C); a higher row is further up. A robot moves one tile up, down, left or right onto
  a clear tile, and paints the tile directly above or below it with the colour loaded in its
  spray gun, which it can change to any available colour. A painted tile can never be entered
  again, so rows must be painted in a sensible order. Actions have costs (moving up 3, other
  moves 1, painting 2, changing colour 5) and the planner minimises their total. In tasks,
  every tile without a robot starts clear; unless told otherwise robot1 starts with white
  and robot2 with black paint.
# How the dashboard draws a state (domains/README.md, "picture").
picture: grid
planner:
  config: lama-first
aliases: [floor-tile]

types:
  robot:
    meaning: a painting robot with one spray gun
    nouns: [robot, robots]
  tile:
    meaning: a floor tile of the grid, named tile_R-C for row R and column C
    nouns: [tile, tiles, floor tile, floor tiles]
  color:
    meaning: a paint colour
    nouns: [color, colors, colour, colours]

predicates:
  robot-at:
    meaning: "robot {0} stands on tile {1}"
    templates: ["{0} is at {1}", "{0} is on {1}"]
  up:
    meaning: "tile {0} lies directly above tile {1}"
    templates: ["{0} is up from {1}", "{0} is above {1}"]
  down:
    meaning: "tile {0} lies directly below tile {1}"
    templates: ["{0} is down from {1}", "{0} is below {1}"]
  right:
    meaning: "tile {0} lies directly to the right of tile {1}"
    templates: ["{0} is right of {1}", "{0} is to the right of {1}"]
  left:
    meaning: "tile {0} lies directly to the left of tile {1}"
    templates: ["{0} is left of {1}", "{0} is to the left of {1}"]
  clear:
    meaning: "tile {0} is unpainted and no robot stands on it"
    templates: ["{0} is clear", "{0} is unpainted and unoccupied"]
  painted:
    meaning: "tile {0} has been painted in colour {1}"
    # The task texts state a goal colour as "tile_1-1 is white": the colour is the second
    # argument, so the bare form only matches when {1} names a colour.
    templates: ["{0} is painted {1}", "{0} is painted in {1}", "{0} is {1}"]
  robot-has:
    meaning: "robot {0} has colour {1} loaded in its spray gun"
    templates: ["{0} has {1} paint", "{0} has the color {1}", "{0} paints in {1}"]
  available-color:
    meaning: "colour {0} can be loaded into a spray gun"
    templates: ["each robot can paint in color {0}", "color {0} is available", "{0} is available"]
  free-color:
    meaning: "robot {0} has no colour loaded (part of the IPC vocabulary; no action uses it)"
    templates: ["{0} has no color loaded"]

actions:
  change-color:
    meaning: reload a robot's spray gun with another available colour
    template: "{0} changes its color from {1} to {2}"
  paint-up:
    meaning: paint the clear tile directly above the robot
    template: "{0} on {2} paints {1} above it {3}"
  paint-down:
    meaning: paint the clear tile directly below the robot
    template: "{0} on {2} paints {1} below it {3}"
  up:
    meaning: move a robot one tile up
    template: "{0} moves up from {1} to {2}"
  down:
    meaning: move a robot one tile down
    template: "{0} moves down from {1} to {2}"
  right:
    meaning: move a robot one tile right
    template: "{0} moves right from {1} to {2}"
  left:
    meaning: move a robot one tile left
    template: "{0} moves left from {1} to {2}"

example:
  task: |
    You have 3 rows and 2 columns of unpainted floor tiles.
    tile_0-1 tile_0-2
    tile_1-1 tile_1-2
    tile_2-1 tile_2-2
    You have 1 robot.
    Each robot can paint in color white or black.
    robot1 is at tile_0-1.
    Your goal is to paint the grid in the following pattern:
    tile_2-1 is white; tile_1-1 is white; tile_1-2 is black.
  extraction:
    objects:
      - {name: tile_0-1, type: tile}
      - {name: tile_0-2, type: tile}
      - {name: tile_1-1, type: tile}
      - {name: tile_1-2, type: tile}
      - {name: tile_2-1, type: tile}
      - {name: tile_2-2, type: tile}
      - {name: robot1, type: robot}
      - {name: white, type: color}
      - {name: black, type: color}
    init:
      - {predicate: robot-at, args: [robot1, tile_0-1]}
      - {predicate: robot-has, args: [robot1, white]}
      - {predicate: available-color, args: [white]}
      - {predicate: available-color, args: [black]}
      - {predicate: clear, args: [tile_0-2]}
      - {predicate: clear, args: [tile_1-1]}
      - {predicate: clear, args: [tile_1-2]}
      - {predicate: clear, args: [tile_2-1]}
      - {predicate: clear, args: [tile_2-2]}
      - {predicate: up, args: [tile_1-1, tile_0-1]}
      - {predicate: up, args: [tile_1-2, tile_0-2]}
      - {predicate: up, args: [tile_2-1, tile_1-1]}
      - {predicate: up, args: [tile_2-2, tile_1-2]}
      - {predicate: down, args: [tile_0-1, tile_1-1]}
      - {predicate: down, args: [tile_0-2, tile_1-2]}
      - {predicate: down, args: [tile_1-1, tile_2-1]}
      - {predicate: down, args: [tile_1-2, tile_2-2]}
      - {predicate: right, args: [tile_0-2, tile_0-1]}
      - {predicate: right, args: [tile_1-2, tile_1-1]}
      - {predicate: right, args: [tile_2-2, tile_2-1]}
      - {predicate: left, args: [tile_0-1, tile_0-2]}
      - {predicate: left, args: [tile_1-1, tile_1-2]}
      - {predicate: left, args: [tile_2-1, tile_2-2]}
    goal:
      - {predicate: painted, args: [tile_2-1, white]}
      - {predicate: painted, args: [tile_1-1, white]}
      - {predicate: painted, args: [tile_1-2, black]}

# Unless the text says otherwise: a tile no robot stands on and not painted is clear, robot1
# starts with white paint and robot2 with black.
defaults:
  init:
    - {states: "every tile is clear", unless: [robot-at, painted]}
    - {states: "robot1 has white paint", unless: [free-color]}
    - {states: "robot2 has black paint", unless: [free-color]}

# The grid as tasks draw it, one row a line: a tile drawn below another is up from it (row
# numbers grow downwards in the drawing and upwards on the floor).
layout:
  sized_by: "you have {rows} rows and {columns} columns of unpainted floor tiles"
  right: ["{1} is right of {0}", "{0} is left of {1}"]
  below: ["{1} is up from {0}", "{0} is down from {1}"]
