domain: grippers
tasks:
  - id: plain-unseen
    solved: true
    text: |
      You control 1 robots, each robot has a left gripper and a right gripper.
      There are 3 rooms and 2 balls.
      robot1 is in room2.
      ball1 is in room1. ball2 is in room3.
      The robots' grippers are free.
      Your goal is to transport the balls to their destinations.
      ball1 should be in room3.
      ball2 should be in room1.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              room3 - room, ball1 - object, ball2 - object]
    init: ["(at-robby robot1 room2)", "(at ball1 room1)", "(at ball2 room3)", "(free robot1 lgripper1)",
           "(free robot1 rgripper1)"]
    goal: ["(at ball1 room3)", "(at ball2 room1)"]
  - id: free-move
    solved: true
    text: |
      You control 1 robots, each robot has a left gripper and a right gripper.
      There are 2 rooms and 1 balls. robot1 is in room1. ball1 is in room1.
      The robots' grippers are free.
      Move ball1 to room2.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              ball1 - object]
    init: ["(at-robby robot1 room1)", "(at ball1 room1)", "(free robot1 lgripper1)",
           "(free robot1 rgripper1)"]
    goal: ["(at ball1 room2)"]
  - id: free-bring
    text: |
      There is one robot, robot1, with a left gripper and a right gripper, both free.
      Rooms: room1, room2. Balls: ball1, ball2, both in room2. The robot is in room1.
      Please bring ball1 and ball2 to room1.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              ball1 - object, ball2 - object]
    init: ["(free robot1 lgripper1)", "(free robot1 rgripper1)", "(at ball1 room2)", "(at ball2 room2)",
           "(at-robby robot1 room1)"]
    goal: ["(at ball1 room1)", "(at ball2 room1)"]
  - id: free-list
    solved: true
    text: |
      You control 2 robots, each robot has a left gripper and a right gripper.
      There are 2 rooms and 3 balls.
      robot1 and robot2 are in room1.
      ball1, ball2 and ball3 are in room1.
      The robots' grippers are free.
      Your goal is to transport the balls to their destinations.
      ball1, ball2 and ball3 should be in room2.
    objects: [robot1 - robot, robot2 - robot, lgripper1 - gripper, rgripper1 - gripper,
              lgripper2 - gripper, rgripper2 - gripper, room1 - room, room2 - room, ball1 - object,
              ball2 - object, ball3 - object]
    init: ["(at-robby robot1 room1)", "(at-robby robot2 room1)", "(at ball1 room1)", "(at ball2 room1)",
           "(at ball3 room1)", "(free robot1 lgripper1)", "(free robot1 rgripper1)",
           "(free robot2 lgripper2)", "(free robot2 rgripper2)"]
    goal: ["(at ball1 room2)", "(at ball2 room2)", "(at ball3 room2)"]
  - id: free-end-up
    solved: true
    text: |
      You control 1 robots, each robot has a left gripper and a right gripper.
      There are 2 rooms and 1 balls. robot1 is in room2. ball1 is in room2.
      The robots' grippers are free.
      ball1 must end up in room1.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              ball1 - object]
    init: ["(at-robby robot1 room2)", "(at ball1 room2)", "(free robot1 lgripper1)",
           "(free robot1 rgripper1)"]
    goal: ["(at ball1 room1)"]
  - id: free-all-balls
    solved: true
    text: |
      You control 1 robots, each robot has a left gripper and a right gripper.
      There are 2 rooms and 2 balls. robot1 is in room1. All balls are in room1.
      The robots' grippers are free.
      I need all balls in room2.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              ball1 - object, ball2 - object]
    init: ["(at-robby robot1 room1)", "(at ball1 room1)", "(at ball2 room1)", "(free robot1 lgripper1)",
           "(free robot1 rgripper1)"]
    goal: ["(at ball1 room2)", "(at ball2 room2)"]
  - id: free-deliver
    text: |
      Hi! My robot robot1 is in room1 and has a left gripper and a right gripper, which are free.
      ball1 is in room1. There is also room2.
      Deliver ball1 to room2.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              ball1 - object]
    init: ["(at-robby robot1 room1)", "(free robot1 lgripper1)", "(free robot1 rgripper1)",
           "(at ball1 room1)"]
    goal: ["(at ball1 room2)"]
  - id: free-goal-colon
    solved: true
    text: |
      You control 1 robots, each robot has a left gripper and a right gripper.
      There are 3 rooms and 2 balls. robot1 is in room3. ball1 is in room1. ball2 is in room2.
      The robots' grippers are free.
      Goal: ball1 is in room2 and ball2 is in room1.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              room3 - room, ball1 - object, ball2 - object]
    init: ["(at-robby robot1 room3)", "(at ball1 room1)", "(at ball2 room2)", "(free robot1 lgripper1)",
           "(free robot1 rgripper1)"]
    goal: ["(at ball1 room2)", "(at ball2 room1)"]
  - id: free-should-be
    solved: true
    text: |
      You control 1 robots, each robot has a left gripper and a right gripper.
      There are 2 rooms and 2 balls. robot1 is in room1. ball1 and ball2 are in room2.
      The robots' grippers are free.
      Both balls should be in room1 when you are done.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              ball1 - object, ball2 - object]
    init: ["(at-robby robot1 room1)", "(at ball1 room2)", "(at ball2 room2)", "(free robot1 lgripper1)",
           "(free robot1 rgripper1)"]
    goal: ["(at ball1 room1)", "(at ball2 room1)"]
  - id: free-carrying
    solved: true
    text: |
      You control 1 robots, each robot has a left gripper and a right gripper.
      There are 2 rooms and 1 balls. robot1 is in room1. ball1 is in room2.
      The robots' grippers are free.
      In the end ball1 should be in room1.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              ball1 - object]
    init: ["(at-robby robot1 room1)", "(at ball1 room2)", "(free robot1 lgripper1)",
           "(free robot1 rgripper1)"]
    goal: ["(at ball1 room1)"]
