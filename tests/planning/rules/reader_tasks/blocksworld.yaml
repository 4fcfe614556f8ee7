# Tasks worded the way different people write them, each with its true extraction. The rules
# extractor must state only these facts, and state all of them or say what it could not read.
domain: blocksworld
tasks:
  - id: plain-unseen
    solved: true
    text: |
      You have 4 blocks.
      b1 is on top of b4.
      b4 is on the table.
      b2 is on the table.
      b3 is on top of b2.
      b1 is clear.
      b3 is clear.
      Your arm is empty.
      Your goal is to move the blocks.
      b4 should be on top of b3.
      b2 should be on top of b1.
    objects: [b1 - object, b2 - object, b3 - object, b4 - object]
    init: ["(on b1 b4)", "(on-table b4)", "(on-table b2)", "(on b3 b2)", "(clear b1)", "(clear b3)",
           "(arm-empty)"]
    goal: ["(on b4 b3)", "(on b2 b1)"]
  - id: free-terse
    solved: true
    text: |
      Blocks: b1, b2, b3. b1 is on the table. b2 is on the table. b3 is on b1.
      b2 is clear. b3 is clear. The hand is empty.
      Goal: b1 is on b2.
    objects: [b1 - object, b2 - object, b3 - object]
    init: ["(on-table b1)", "(on-table b2)", "(on b3 b1)", "(clear b2)", "(clear b3)", "(arm-empty)"]
    goal: ["(on b1 b2)"]
  - id: free-list-table
    solved: true
    text: |
      I have 3 blocks: a1, a2 and a3. a1, a2 and a3 are on the table.
      All of them are clear and the arm is empty.
      I want a1 on top of a2 and a2 on top of a3.
    objects: [a1 - object, a2 - object, a3 - object]
    init: ["(on-table a1)", "(on-table a2)", "(on-table a3)", "(clear a1)", "(clear a2)", "(clear a3)",
           "(arm-empty)"]
    goal: ["(on a1 a2)", "(on a2 a3)"]
  - id: free-imperative
    solved: true
    text: |
      There are 2 blocks, b1 and b2, both on the table and both clear. Your hand is empty.
      Put b1 on b2.
    objects: [b1 - object, b2 - object]
    init: ["(on-table b1)", "(on-table b2)", "(clear b1)", "(clear b2)", "(arm-empty)"]
    goal: ["(on b1 b2)"]
  - id: free-sits
    solved: true
    text: |
      You have 3 blocks. b3 sits on b1. b1 sits on the table. b2 sits on the table.
      Nothing is on top of b3. Nothing is on top of b2. The arm is empty.
      Make sure b1 is on top of b3.
    objects: [b1 - object, b2 - object, b3 - object]
    init: ["(on b3 b1)", "(on-table b1)", "(on-table b2)", "(clear b3)", "(clear b2)", "(arm-empty)"]
    goal: ["(on b1 b3)"]
  - id: free-holding
    solved: true
    text: |
      We have 3 blocks. You are holding b2. b1 is on the table and b3 is on the table.
      b1 is clear. b3 is clear.
      In the end, b2 must be on top of b3 and b3 must be on top of b1.
    objects: [b1 - object, b2 - object, b3 - object]
    init: ["(holding b2)", "(on-table b1)", "(on-table b3)", "(clear b1)", "(clear b3)"]
    goal: ["(on b2 b3)", "(on b3 b1)"]
  - id: free-tower
    text: |
      You have 3 blocks, a, b and c, all on the table and clear; the arm holds nothing.
      Stack them into a tower with a on top of b and b on top of c.
    objects: [a - object, b - object, c - object]
    init: ["(on-table a)", "(on-table b)", "(on-table c)", "(clear a)", "(clear b)", "(clear c)",
           "(arm-empty)"]
    goal: ["(on a b)", "(on b c)"]
  - id: free-verbose
    solved: true
    text: |
      Imagine a table with 2 blocks on it, called b1 and b2. b1 is on the table. b2 is on top of b1.
      b2 is clear, and your arm is empty right now.
      What I would like is that b1 ends up on top of b2.
    objects: [b1 - object, b2 - object]
    init: ["(on-table b1)", "(on b2 b1)", "(clear b2)", "(arm-empty)"]
    goal: ["(on b1 b2)"]
  - id: free-end-up
    solved: true
    text: |
      You have 2 blocks. b1 is on the table. b2 is on the table. b1 is clear. b2 is clear.
      Your arm is empty.
      b2 should end up on top of b1.
    objects: [b1 - object, b2 - object]
    init: ["(on-table b1)", "(on-table b2)", "(clear b1)", "(clear b2)", "(arm-empty)"]
    goal: ["(on b2 b1)"]
  - id: free-stacked
    solved: true
    text: |
      You have 3 blocks. b1 is stacked on b2. b2 is stacked on b3. b3 is on the table.
      b1 is clear. The arm is empty.
      Your goal is that b3 is stacked on b1.
    objects: [b1 - object, b2 - object, b3 - object]
    init: ["(on b1 b2)", "(on b2 b3)", "(on-table b3)", "(clear b1)", "(arm-empty)"]
    goal: ["(on b3 b1)"]
  - id: plain-unseen-8-blocks
    solved: true
    text: |
      You have 8 blocks.
      b3 is on top of b7.
      b5 is on top of b2.
      b7 is on top of b1.
      b8 is on top of b4.
      b1 is on the table.
      b4 is on top of b6.
      b2 is on the table.
      b6 is on the table.
      b3 is clear.
      b5 is clear.
      b8 is clear.
      Your arm is empty.
      Your goal is to move the blocks.
      b1 should be on top of b5.
      b5 should be on top of b8.
      b2 should be on top of b6.
      b7 should be on top of b4.
      b4 should be on top of b3.
    objects: [b1 - object, b2 - object, b3 - object, b4 - object, b5 - object, b6 - object, b7 - object,
              b8 - object]
    init: ["(arm-empty)", "(clear b3)", "(clear b5)", "(clear b8)", "(on b3 b7)", "(on b4 b6)", "(on b5 b2)",
           "(on b7 b1)", "(on b8 b4)", "(on-table b1)", "(on-table b2)", "(on-table b6)"]
    goal: ["(on b1 b5)", "(on b2 b6)", "(on b4 b3)", "(on b5 b8)", "(on b7 b4)"]
  - id: plain-unseen-9-blocks
    solved: true
    text: |
      You have 9 blocks.
      b9 is on top of b4.
      b6 is on top of b8.
      b4 is on top of b2.
      b5 is on top of b3.
      b3 is on top of b7.
      b2 is on the table.
      b8 is on the table.
      b1 is on the table.
      b7 is on the table.
      b9 is clear.
      b6 is clear.
      b1 is clear.
      b5 is clear.
      Your arm is empty.
      Your goal is to move the blocks.
      b4 should be on top of b1.
      b1 should be on top of b6.
      b6 should be on top of b9.
      b3 should be on top of b5.
      b8 should be on top of b2.
      b7 should be on top of b8.
    objects: [b1 - object, b2 - object, b3 - object, b4 - object, b5 - object, b6 - object, b7 - object,
              b8 - object, b9 - object]
    init: ["(arm-empty)", "(clear b1)", "(clear b5)", "(clear b6)", "(clear b9)", "(on b3 b7)", "(on b4 b2)",
           "(on b5 b3)", "(on b6 b8)", "(on b9 b4)", "(on-table b1)", "(on-table b2)", "(on-table b7)",
           "(on-table b8)"]
    goal: ["(on b1 b6)", "(on b3 b5)", "(on b4 b1)", "(on b6 b9)", "(on b7 b8)", "(on b8 b2)"]
  - id: free-engineer-terse
    text: |
      3 blocks: b1 b2 b3. b2 on b1. b1, b3 on table. b2, b3 clear. Arm empty.
      Target: b1 on b3, b3 on b2.
    objects: [b1 - object, b2 - object, b3 - object]
    init: ["(on b2 b1)", "(on-table b1)", "(on-table b3)", "(clear b2)", "(clear b3)", "(arm-empty)"]
    goal: ["(on b1 b3)", "(on b3 b2)"]
  - id: free-non-native
    text: |
      We are having 3 blocks, they are called b1, b2 and b3. The block b1 is staying on the table,
      also b2 is staying on the table. b3 is put on the b2. Over b1 and over b3 there is nothing.
      The arm is not holding anything.
      Please make that b2 is on the b3.
    objects: [b1 - object, b2 - object, b3 - object]
    init: ["(on-table b1)", "(on-table b2)", "(on b3 b2)", "(clear b1)", "(clear b3)", "(arm-empty)"]
    goal: ["(on b2 b3)"]
  - id: free-bullets
    text: |
      Blocks:
      - b1: on the table, clear
      - b2: on the table
      - b3: on b2, clear
      - b4: on the table, clear
      The arm is empty.
      Goal:
      - b2 on top of b1
      - b4 on top of b2
      - b3 on the table
    objects: [b1 - object, b2 - object, b3 - object, b4 - object]
    init: ["(on-table b1)", "(on-table b2)", "(on b3 b2)", "(on-table b4)", "(clear b1)", "(clear b3)",
           "(clear b4)", "(arm-empty)"]
    goal: ["(on b2 b1)", "(on b4 b2)", "(on-table b3)"]
  - id: free-mixed-passive
    text: |
      Three blocks are given: c1, c2 and c3. c1 has been placed on the table, c2 is stacked on c1,
      and the table also holds c3. Nothing is on c2 or on c3, and nothing is being held by the arm.
      c1 is to be put on c3, and c3 is to be put on c2.
    objects: [c1 - object, c2 - object, c3 - object]
    init: ["(on-table c1)", "(on c2 c1)", "(on-table c3)", "(clear c2)", "(clear c3)", "(arm-empty)"]
    goal: ["(on c1 c3)", "(on c3 c2)"]
