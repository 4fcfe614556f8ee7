id: visitall
title: Visitall
description: >
  A robot walks over a grid of places, stepping only between connected places, and must visit a
  given set of places (standing on a place counts as visiting it). A task lists the places, which
  pairs are connected, where the robot starts and which places must have been visited.
aliases: [grid-visit-all]
# How the dashboard draws a state (domains/README.md, "picture").
picture: grid
planner:
  config: lama-first

types:
  place:
    meaning: a cell of the grid the robot can stand on
    nouns: [place, places]

predicates:
  connected:
    meaning: "the robot can step from {0} to {1}"
    # Connections are symmetric: "A and B are connected" states both directions, so each phrase
    # is listed with its slots in both orders (every matching template contributes its fact).
    templates:
      - "{0} and {1} are connected"
      - "{1} and {0} are connected"
      - "{0} is connected to {1}"
      - "{1} is connected to {0}"
  at-robot:
    meaning: "the robot stands on {0}"
    templates:
      - "the robot is at {0}"
      - "the robot is in {0}"
      - "the robot is on {0}"
      - "you are at {0}"
  visited:
    meaning: "the robot has stood on {0} at some time"
    templates:
      - "{0} has been visited"
      - "{0} is visited"
    negated_templates:
      - "{0} has not been visited"
      - "{0} is unvisited"

actions:
  move:
    meaning: step from the current place to a connected place
    template: "move from {0} to {1}"

example:
  task: |
    There are 4 places: place_0, place_1, place_2, place_3.
    place_0 and place_1 are connected.
    place_1 and place_2 are connected.
    place_1 and place_3 are connected.
    The robot is at place_0.
    place_0 has been visited.
    Your goal is to visit places.
    place_2 and place_3 should be visited.
  extraction:
    objects:
      - {name: place_0, type: place}
      - {name: place_1, type: place}
      - {name: place_2, type: place}
      - {name: place_3, type: place}
    init:
      - {predicate: connected, args: [place_0, place_1]}
      - {predicate: connected, args: [place_1, place_0]}
      - {predicate: connected, args: [place_1, place_2]}
      - {predicate: connected, args: [place_2, place_1]}
      - {predicate: connected, args: [place_1, place_3]}
      - {predicate: connected, args: [place_3, place_1]}
      - {predicate: at-robot, args: [place_0]}
      - {predicate: visited, args: [place_0]}
    goal:
      - {predicate: visited, args: [place_2]}
      - {predicate: visited, args: [place_3]}
