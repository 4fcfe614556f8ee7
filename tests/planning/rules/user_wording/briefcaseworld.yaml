# The IPC briefcase domain (../shared/bench/ipc-classical/briefcaseworld, typed: portable,
# location), its drafted glossary with these templates reworded by hand; see hanoi.yaml.
suite: briefcaseworld
templates:
  at: ["{0} is at {1}", "{0} lies at {1}"]
  in: ["{0} is in the briefcase"]
  is-at: ["the briefcase is at {0}"]
tasks:
  - problem: p01
    style: typed lists with colons, one fact a sentence
    solved: true
    text: |
      Locations: l0, l1. Portables: o0.
      o0 is at l1. The briefcase is at l1.
      Goal: o0 is at l1 and the briefcase is at l0.
  - problem: p02
    style: there-are counts with names, facts joined by and
    solved: true
    text: |
      There are 3 locations: l0, l1 and l2. There are 2 portables, o0 and o1.
      o0 and o1 lie at l2, and the briefcase is at l2.
      We need o0 at l0, o1 at l2 and the briefcase at l0.
  - problem: p03
    style: one sentence per fact, goal as obligations
    solved: true
    text: |
      l0, l1, l2 and l3 are locations. o0, o1 and o2 are portables.
      o0 is at l0. o1 is at l1. o2 is at l1. The briefcase is at l0.
      o0 should be at l0. o1 should be at l0. o2 should be at l2. The briefcase should be at l1.
