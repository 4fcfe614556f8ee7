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
