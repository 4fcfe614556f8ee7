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
  - id: plain-unseen-1-robot-4-rooms
    solved: true
    text: |
      You control 1 robots, each robot has a left gripper and a right gripper.
      There are 4 rooms and 3 balls.
      robot1 is in room4.
      ball1 is in room2. ball3 is in room1. ball2 is in room4.
      The robots' grippers are free.
      Your goal is to transport the balls to their destinations.
      ball1 should be in room1.
      ball2 should be in room3.
      ball3 should be in room2.
    objects: [lgripper1 - gripper, rgripper1 - gripper, ball1 - object, ball2 - object, ball3 - object,
              robot1 - robot, room1 - room, room2 - room, room3 - room, room4 - room]
    init: ["(at ball1 room2)", "(at ball2 room4)", "(at ball3 room1)", "(at-robby robot1 room4)",
           "(free robot1 lgripper1)", "(free robot1 rgripper1)"]
    goal: ["(at ball1 room1)", "(at ball2 room3)", "(at ball3 room2)"]
  - id: plain-unseen-4-robots
    solved: true
    text: |
      You control 4 robots, each robot has a left gripper and a right gripper.
      There are 3 rooms and 5 balls.
      robot3 is in room1. robot1 is in room3. robot4 is in room2. robot2 is in room1.
      ball4 is in room2. ball1 is in room1. ball5 is in room3. ball2 is in room3. ball3 is in room2.
      The robots' grippers are free.
      Your goal is to transport the balls to their destinations.
      ball1 should be in room3.
      ball2 should be in room1.
      ball3 should be in room1.
      ball4 should be in room3.
      ball5 should be in room2.
    objects: [lgripper1 - gripper, lgripper2 - gripper, lgripper3 - gripper, lgripper4 - gripper,
              rgripper1 - gripper, rgripper2 - gripper, rgripper3 - gripper, rgripper4 - gripper,
              ball1 - object, ball2 - object, ball3 - object, ball4 - object, ball5 - object, robot1 - robot,
              robot2 - robot, robot3 - robot, robot4 - robot, room1 - room, room2 - room, room3 - room]
    init: ["(at ball1 room1)", "(at ball2 room3)", "(at ball3 room2)", "(at ball4 room2)", "(at ball5 room3)",
           "(at-robby robot1 room3)", "(at-robby robot2 room1)", "(at-robby robot3 room1)",
           "(at-robby robot4 room2)", "(free robot1 lgripper1)", "(free robot1 rgripper1)",
           "(free robot2 lgripper2)", "(free robot2 rgripper2)", "(free robot3 lgripper3)",
           "(free robot3 rgripper3)", "(free robot4 lgripper4)", "(free robot4 rgripper4)"]
    goal: ["(at ball1 room3)", "(at ball2 room1)", "(at ball3 room1)", "(at ball4 room3)", "(at ball5 room2)"]
  - id: free-fleet-ticket
    text: |
      TICKET FLT-2291
      Fleet: robot1, robot2 (left + right gripper each, all grippers free)
      Rooms: room1, room2
      Positions: robot1 in room1; robot2 in room2
      Payload: ball1 in room1; ball2 in room2; ball3 in room2
      Requested state: ball1 in room2; ball2 in room1; ball3 in room1
    objects: [robot1 - robot, robot2 - robot, lgripper1 - gripper, rgripper1 - gripper,
              lgripper2 - gripper, rgripper2 - gripper, room1 - room, room2 - room, ball1 - object,
              ball2 - object, ball3 - object]
    init: ["(free robot1 lgripper1)", "(free robot1 rgripper1)", "(free robot2 lgripper2)",
           "(free robot2 rgripper2)", "(at-robby robot1 room1)", "(at-robby robot2 room2)",
           "(at ball1 room1)", "(at ball2 room2)", "(at ball3 room2)"]
    goal: ["(at ball1 room2)", "(at ball2 room1)", "(at ball3 room1)"]
  - id: free-numbered-steps
    text: |
      1. There are 2 rooms: room1 and room2.
      2. There is 1 robot, robot1, and it is in room2.
      3. robot1 has a left gripper and a right gripper; both are free.
      4. ball1 and ball2 are in room2.
      5. Goal: ball1 and ball2 should be in room1.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              ball1 - object, ball2 - object]
    init: ["(at-robby robot1 room2)", "(free robot1 lgripper1)", "(free robot1 rgripper1)",
           "(at ball1 room2)", "(at ball2 room2)"]
    goal: ["(at ball1 room1)", "(at ball2 room1)"]
  - id: free-verbose-manager
    text: |
      Good morning team, a quick update on the ball logistics before our sync. As discussed, we have
      a single robot, robot1, which is equipped with a left gripper and a right gripper, and both
      grippers are currently free. The facility consists of three rooms: room1, room2 and room3.
      robot1 is currently stationed in room2. Regarding inventory, ball1 is located in room1 and
      ball2 is located in room3. The expected outcome by end of day is that ball1 is in room3 and
      ball2 is in room2. Let me know if anything is unclear. Best regards.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              room3 - room, ball1 - object, ball2 - object]
    init: ["(free robot1 lgripper1)", "(free robot1 rgripper1)", "(at-robby robot1 room2)",
           "(at ball1 room1)", "(at ball2 room3)"]
    goal: ["(at ball1 room3)", "(at ball2 room2)"]
  - id: free-non-native
    text: |
      Robot robot1 have two grippers, one left and one right, both of them is free. There is 2 room,
      room1 and room2, and robot1 stay in room1. The balls ball1 and ball2 is also in room1.
      I want that you bring ball1 and ball2 to room2, please.
    objects: [robot1 - robot, lgripper1 - gripper, rgripper1 - gripper, room1 - room, room2 - room,
              ball1 - object, ball2 - object]
    init: ["(free robot1 lgripper1)", "(free robot1 rgripper1)", "(at-robby robot1 room1)",
           "(at ball1 room1)", "(at ball2 room1)"]
    goal: ["(at ball1 room2)", "(at ball2 room2)"]
