id: grippers
title: Grippers
description: >
  Robots move between rooms and carry balls. Every robot has a left and a right gripper and can
  hold one ball in each; any robot can drive from any room to any other. A task says where the
  robots and balls are and in which rooms the balls must end up.
aliases: [gripper-strips]
# How the dashboard draws a state (domains/README.md, "picture").
picture: rooms
planner:
  config: lama-first

# The balls are of the PDDL root type `object` (as in the IPC formulation), which a glossary does
# not gloss; they are recognised from the facts that place them.
types:
  room:
    meaning: a room the robots drive between and the balls lie in
    nouns: [room, rooms]
  robot:
    meaning: a mobile robot with two grippers
    nouns: [robot, robots]
  gripper:
    meaning: one gripper (hand) of a robot, holding at most one ball
    nouns: [gripper, grippers]

predicates:
  at-robby:
    meaning: "robot {0} is in room {1}"
    # The same words as `at`: the argument types (a robot, or any other object) tell them apart.
    templates:
      - "{0} is in {1}"
      - "{0} is at {1}"
      - "move {0} to {1}"
      - "bring {0} to {1}"
      - "deliver {0} to {1}"
      - "take {0} to {1}"
      - "carry {0} to {1}"
  at:
    meaning: "{0} lies in room {1}"
    templates:
      - "{0} is in {1}"
      - "{0} is at {1}"
      - "{0} lies in {1}"
      - "move {0} to {1}"
      - "bring {0} to {1}"
      - "deliver {0} to {1}"
      - "take {0} to {1}"
      - "carry {0} to {1}"
  free:
    meaning: "gripper {1} of robot {0} holds nothing"
    # "The robots' grippers are free" reads as every robot's own grippers (the plural nouns
    # quantify; the possessive pairs each robot with the grippers it has).
    templates:
      - "{0}'s {1} is free"
      - "{0}'s gripper {1} is free"
      - "{1} of {0} is free"
      - "{0}'s {1} is empty"
  carry:
    meaning: "robot {0} holds {1} in its gripper {2}"
    templates:
      - "{0} is carrying {1} in {2}"
      - "{0} is carrying {1} with {2}"
      - "{0} carries {1} in {2}"
      - "{0} is holding {1} in {2}"
      - "{1} is held by {0} in {2}"

actions:
  move:
    meaning: drive a robot from one room to another
    template: "move {0} from {1} to {2}"
  pick:
    meaning: grasp a ball lying in the robot's room with one of its free grippers
    template: "use {0}'s {3} to pick up {1} in {2}"
  drop:
    meaning: release a carried ball into the robot's room
    template: "use {0}'s {3} to drop {1} in {2}"

example:
  task: |
    You control 1 robot, each robot has a left gripper and a right gripper.
    There are 3 rooms and 2 balls.
    robot1 is in room1.
    ball1 is in room2. ball2 is in room3.
    The robots' grippers are free.
    Your goal is to transport the balls to their destinations.
    ball1 should be in room3.
    ball2 should be in room1.
  extraction:
    objects:
      - {name: robot1, type: robot}
      - {name: lgripper1, type: gripper}
      - {name: rgripper1, type: gripper}
      - {name: room1, type: room}
      - {name: room2, type: room}
      - {name: room3, type: room}
      - {name: ball1, type: object}
      - {name: ball2, type: object}
    init:
      - {predicate: at-robby, args: [robot1, room1]}
      - {predicate: at, args: [ball1, room2]}
      - {predicate: at, args: [ball2, room3]}
      - {predicate: free, args: [robot1, lgripper1]}
      - {predicate: free, args: [robot1, rgripper1]}
    goal:
      - {predicate: at, args: [ball1, room3]}
      - {predicate: at, args: [ball2, room1]}
