# The IPC hanoi domain (../shared/bench/ipc-classical/hanoi, untyped), its glossary drafted from
# the PDDL and these templates reworded by hand; tasks worded as other people word them, each the
# truth of the bench's problem of that id. `solved`: read to exactly that problem today.
suite: hanoi
templates:
  smaller: ["{1} is smaller than {0}", "{0} is larger than {1}"]
  "on": ["{0} is on {1}", "{0} sits on {1}", "{0} is on top of {1}"]
  clear: ["{0} is clear", "nothing is on {0}"]
tasks:
  - problem: p01
    style: one sentence per fact, the objects listed first
    solved: true
    text: |
      The objects are peg1, peg2, peg3 and d1.
      d1 is smaller than peg1.
      d1 is smaller than peg2.
      d1 is smaller than peg3.
      peg2 is clear.
      peg3 is clear.
      d1 is clear.
      d1 is on peg1.
      The goal is: d1 is on peg3.
  - problem: p02
    style: lists, a pronoun-free prose paragraph
    solved: true
    # A line ends after "peg2,": the sentence goes on (it ends nowhere but its full stop).
    text: |
      The objects are peg1, peg2, peg3, d1 and d2. d1 and d2 are smaller than peg1, peg2 and
      peg3. d1 is smaller than d1 and d2. d2 sits on peg1, and d1 sits on d2. Nothing is on peg2,
      peg3 or d1. Goal: d2 is on top of peg3 and d1 is on top of d2.
  - problem: p03
    style: larger-than, counted objects in parentheses
    solved: true
    # Read to exactly the problem, with one sentence reported unread: "three pegs (peg1, peg2,
    # peg3)", names in parentheses after a count of a noun the glossary does not know (the domain
    # is untyped), is no declaration the reader knows; the objects are found from the facts.
    text: |
      There are three pegs (peg1, peg2, peg3) and three discs (d1, d2, d3).
      peg1 is larger than d1, d2, and d3. peg2 is larger than d1, d2, and d3.
      peg3 is larger than d1, d2, and d3. d1 is smaller than d1, d2 and d3. d2 is smaller than
      d2 and d3.
      d3 is on peg1. d2 is on d3. d1 is on d2. peg2, peg3 and d1 are clear.
      I want d3 on peg3, d2 on d3 and d1 on d2.
