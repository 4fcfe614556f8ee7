# Plain tasks in the sentence style of ../shared/bench/llmp/termes/pNN.nl, unseen by the reader, each with
# its true extraction by the IPC conventions the text leaves implicit (see domains/termes/domain.yaml).
domain: termes
tasks:
  - id: plain-unseen-3x4
    solved: true
    text: |
      The robot is on a grid with 3 rows and 4 columns.
      pos-0-0 pos-0-1 pos-0-2 pos-0-3
      pos-1-0 pos-1-1 pos-1-2 pos-1-3
      pos-2-0 pos-2-1 pos-2-2 pos-2-3
      The robot is at pos-0-0.
      The depot for new blocks is at pos-0-0.
      The maximum height of blocks is 2.
      Your goal is to build blocks so that the height at pos-2-3 is 2.
      You cannot have an unplaced block at the end.
    objects: [n0 - numb, n1 - numb, n2 - numb, pos-0-0 - position, pos-0-1 - position, pos-0-2 - position,
              pos-0-3 - position, pos-1-0 - position, pos-1-1 - position, pos-1-2 - position,
              pos-1-3 - position, pos-2-0 - position, pos-2-1 - position, pos-2-2 - position,
              pos-2-3 - position]
    init: ["(at pos-0-0)", "(height pos-0-0 n0)", "(height pos-0-1 n0)", "(height pos-0-2 n0)",
           "(height pos-0-3 n0)", "(height pos-1-0 n0)", "(height pos-1-1 n0)", "(height pos-1-2 n0)",
           "(height pos-1-3 n0)", "(height pos-2-0 n0)", "(height pos-2-1 n0)", "(height pos-2-2 n0)",
           "(height pos-2-3 n0)", "(is-depot pos-0-0)", "(neighbor pos-0-0 pos-0-1)",
           "(neighbor pos-0-0 pos-1-0)", "(neighbor pos-0-1 pos-0-0)", "(neighbor pos-0-1 pos-0-2)",
           "(neighbor pos-0-1 pos-1-1)", "(neighbor pos-0-2 pos-0-1)", "(neighbor pos-0-2 pos-0-3)",
           "(neighbor pos-0-2 pos-1-2)", "(neighbor pos-0-3 pos-0-2)", "(neighbor pos-0-3 pos-1-3)",
           "(neighbor pos-1-0 pos-0-0)", "(neighbor pos-1-0 pos-1-1)", "(neighbor pos-1-0 pos-2-0)",
           "(neighbor pos-1-1 pos-0-1)", "(neighbor pos-1-1 pos-1-0)", "(neighbor pos-1-1 pos-1-2)",
           "(neighbor pos-1-1 pos-2-1)", "(neighbor pos-1-2 pos-0-2)", "(neighbor pos-1-2 pos-1-1)",
           "(neighbor pos-1-2 pos-1-3)", "(neighbor pos-1-2 pos-2-2)", "(neighbor pos-1-3 pos-0-3)",
           "(neighbor pos-1-3 pos-1-2)", "(neighbor pos-1-3 pos-2-3)", "(neighbor pos-2-0 pos-1-0)",
           "(neighbor pos-2-0 pos-2-1)", "(neighbor pos-2-1 pos-1-1)", "(neighbor pos-2-1 pos-2-0)",
           "(neighbor pos-2-1 pos-2-2)", "(neighbor pos-2-2 pos-1-2)", "(neighbor pos-2-2 pos-2-1)",
           "(neighbor pos-2-2 pos-2-3)", "(neighbor pos-2-3 pos-1-3)", "(neighbor pos-2-3 pos-2-2)",
           "(succ n1 n0)", "(succ n2 n1)"]
    goal: ["(height pos-0-0 n0)", "(height pos-0-1 n0)", "(height pos-0-2 n0)", "(height pos-0-3 n0)",
           "(height pos-1-0 n0)", "(height pos-1-1 n0)", "(height pos-1-2 n0)", "(height pos-1-3 n0)",
           "(height pos-2-0 n0)", "(height pos-2-1 n0)", "(height pos-2-2 n0)", "(height pos-2-3 n2)",
           "(not (has-block))"]
  - id: plain-unseen-4x4
    solved: true
    text: |
      The robot is on a grid with 4 rows and 4 columns.
      pos-0-0 pos-0-1 pos-0-2 pos-0-3
      pos-1-0 pos-1-1 pos-1-2 pos-1-3
      pos-2-0 pos-2-1 pos-2-2 pos-2-3
      pos-3-0 pos-3-1 pos-3-2 pos-3-3
      The depot for new blocks is at pos-3-1.
      The robot is at pos-3-1.
      The maximum height of blocks is 3.
      Your goal is to build blocks so that the height at pos-1-2 is 3, the height at pos-0-0 is 1.
      You cannot have an unplaced block at the end.
    objects: [n0 - numb, n1 - numb, n2 - numb, n3 - numb, pos-0-0 - position, pos-0-1 - position,
              pos-0-2 - position, pos-0-3 - position, pos-1-0 - position, pos-1-1 - position,
              pos-1-2 - position, pos-1-3 - position, pos-2-0 - position, pos-2-1 - position,
              pos-2-2 - position, pos-2-3 - position, pos-3-0 - position, pos-3-1 - position,
              pos-3-2 - position, pos-3-3 - position]
    init: ["(at pos-3-1)", "(height pos-0-0 n0)", "(height pos-0-1 n0)", "(height pos-0-2 n0)",
           "(height pos-0-3 n0)", "(height pos-1-0 n0)", "(height pos-1-1 n0)", "(height pos-1-2 n0)",
           "(height pos-1-3 n0)", "(height pos-2-0 n0)", "(height pos-2-1 n0)", "(height pos-2-2 n0)",
           "(height pos-2-3 n0)", "(height pos-3-0 n0)", "(height pos-3-1 n0)", "(height pos-3-2 n0)",
           "(height pos-3-3 n0)", "(is-depot pos-3-1)", "(neighbor pos-0-0 pos-0-1)",
           "(neighbor pos-0-0 pos-1-0)", "(neighbor pos-0-1 pos-0-0)", "(neighbor pos-0-1 pos-0-2)",
           "(neighbor pos-0-1 pos-1-1)", "(neighbor pos-0-2 pos-0-1)", "(neighbor pos-0-2 pos-0-3)",
           "(neighbor pos-0-2 pos-1-2)", "(neighbor pos-0-3 pos-0-2)", "(neighbor pos-0-3 pos-1-3)",
           "(neighbor pos-1-0 pos-0-0)", "(neighbor pos-1-0 pos-1-1)", "(neighbor pos-1-0 pos-2-0)",
           "(neighbor pos-1-1 pos-0-1)", "(neighbor pos-1-1 pos-1-0)", "(neighbor pos-1-1 pos-1-2)",
           "(neighbor pos-1-1 pos-2-1)", "(neighbor pos-1-2 pos-0-2)", "(neighbor pos-1-2 pos-1-1)",
           "(neighbor pos-1-2 pos-1-3)", "(neighbor pos-1-2 pos-2-2)", "(neighbor pos-1-3 pos-0-3)",
           "(neighbor pos-1-3 pos-1-2)", "(neighbor pos-1-3 pos-2-3)", "(neighbor pos-2-0 pos-1-0)",
           "(neighbor pos-2-0 pos-2-1)", "(neighbor pos-2-0 pos-3-0)", "(neighbor pos-2-1 pos-1-1)",
           "(neighbor pos-2-1 pos-2-0)", "(neighbor pos-2-1 pos-2-2)", "(neighbor pos-2-1 pos-3-1)",
           "(neighbor pos-2-2 pos-1-2)", "(neighbor pos-2-2 pos-2-1)", "(neighbor pos-2-2 pos-2-3)",
           "(neighbor pos-2-2 pos-3-2)", "(neighbor pos-2-3 pos-1-3)", "(neighbor pos-2-3 pos-2-2)",
           "(neighbor pos-2-3 pos-3-3)", "(neighbor pos-3-0 pos-2-0)", "(neighbor pos-3-0 pos-3-1)",
           "(neighbor pos-3-1 pos-2-1)", "(neighbor pos-3-1 pos-3-0)", "(neighbor pos-3-1 pos-3-2)",
           "(neighbor pos-3-2 pos-2-2)", "(neighbor pos-3-2 pos-3-1)", "(neighbor pos-3-2 pos-3-3)",
           "(neighbor pos-3-3 pos-2-3)", "(neighbor pos-3-3 pos-3-2)", "(succ n1 n0)", "(succ n2 n1)",
           "(succ n3 n2)"]
    goal: ["(height pos-0-0 n1)", "(height pos-0-1 n0)", "(height pos-0-2 n0)", "(height pos-0-3 n0)",
           "(height pos-1-0 n0)", "(height pos-1-1 n0)", "(height pos-1-2 n3)", "(height pos-1-3 n0)",
           "(height pos-2-0 n0)", "(height pos-2-1 n0)", "(height pos-2-2 n0)", "(height pos-2-3 n0)",
           "(height pos-3-0 n0)", "(height pos-3-1 n0)", "(height pos-3-2 n0)", "(height pos-3-3 n0)",
           "(not (has-block))"]
  - id: plain-unseen-2x5-away-from-depot
    solved: true
    text: |
      The robot is on a grid with 2 rows and 5 columns.
      pos-0-0 pos-0-1 pos-0-2 pos-0-3 pos-0-4
      pos-1-0 pos-1-1 pos-1-2 pos-1-3 pos-1-4
      The robot is at pos-1-4.
      The depot for new blocks is at pos-0-0.
      The maximum height of blocks is 2.
      Your goal is to build blocks so that the height at pos-0-2 is 2, the height at pos-1-0 is 1, the height at pos-1-3 is 1.
      You cannot have an unplaced block at the end.
    objects: [n0 - numb, n1 - numb, n2 - numb, pos-0-0 - position, pos-0-1 - position, pos-0-2 - position,
              pos-0-3 - position, pos-0-4 - position, pos-1-0 - position, pos-1-1 - position,
              pos-1-2 - position, pos-1-3 - position, pos-1-4 - position]
    init: ["(at pos-1-4)", "(height pos-0-0 n0)", "(height pos-0-1 n0)", "(height pos-0-2 n0)",
           "(height pos-0-3 n0)", "(height pos-0-4 n0)", "(height pos-1-0 n0)", "(height pos-1-1 n0)",
           "(height pos-1-2 n0)", "(height pos-1-3 n0)", "(height pos-1-4 n0)", "(is-depot pos-0-0)",
           "(neighbor pos-0-0 pos-0-1)", "(neighbor pos-0-0 pos-1-0)", "(neighbor pos-0-1 pos-0-0)",
           "(neighbor pos-0-1 pos-0-2)", "(neighbor pos-0-1 pos-1-1)", "(neighbor pos-0-2 pos-0-1)",
           "(neighbor pos-0-2 pos-0-3)", "(neighbor pos-0-2 pos-1-2)", "(neighbor pos-0-3 pos-0-2)",
           "(neighbor pos-0-3 pos-0-4)", "(neighbor pos-0-3 pos-1-3)", "(neighbor pos-0-4 pos-0-3)",
           "(neighbor pos-0-4 pos-1-4)", "(neighbor pos-1-0 pos-0-0)", "(neighbor pos-1-0 pos-1-1)",
           "(neighbor pos-1-1 pos-0-1)", "(neighbor pos-1-1 pos-1-0)", "(neighbor pos-1-1 pos-1-2)",
           "(neighbor pos-1-2 pos-0-2)", "(neighbor pos-1-2 pos-1-1)", "(neighbor pos-1-2 pos-1-3)",
           "(neighbor pos-1-3 pos-0-3)", "(neighbor pos-1-3 pos-1-2)", "(neighbor pos-1-3 pos-1-4)",
           "(neighbor pos-1-4 pos-0-4)", "(neighbor pos-1-4 pos-1-3)", "(succ n1 n0)", "(succ n2 n1)"]
    goal: ["(height pos-0-0 n0)", "(height pos-0-1 n0)", "(height pos-0-2 n2)", "(height pos-0-3 n0)",
           "(height pos-0-4 n0)", "(height pos-1-0 n1)", "(height pos-1-1 n0)", "(height pos-1-2 n0)",
           "(height pos-1-3 n1)", "(height pos-1-4 n0)", "(not (has-block))"]
