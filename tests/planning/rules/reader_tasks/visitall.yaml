domain: visitall
tasks:
  - id: plain-unseen
    solved: true
    text: |
      There are 4 places: place_0, place_1, place_2, place_3.
      place_0 and place_1 are connected.
      place_1 and place_2 are connected.
      place_2 and place_3 are connected.
      The robot is at place_0.
      place_0 has been visited.
      Your goal is to visit places.
      place_2 and place_3 should be visited.
    objects: [place_0 - place, place_1 - place, place_2 - place, place_3 - place]
    init: ["(connected place_0 place_1)", "(connected place_1 place_0)", "(connected place_1 place_2)",
           "(connected place_2 place_1)", "(connected place_2 place_3)", "(connected place_3 place_2)",
           "(at-robot place_0)", "(visited place_0)"]
    goal: ["(visited place_2)", "(visited place_3)"]
  - id: free-connected-to
    solved: true
    text: |
      There are 3 places: p1, p2, p3. p1 is connected to p2. p2 is connected to p3.
      You are at p1. p1 has been visited.
      Make sure p3 is visited.
    objects: [p1 - place, p2 - place, p3 - place]
    init: ["(connected p1 p2)", "(connected p2 p1)", "(connected p2 p3)", "(connected p3 p2)",
           "(at-robot p1)", "(visited p1)"]
    goal: ["(visited p3)"]
  - id: free-visit-imperative
    solved: true
    text: |
      There are 3 places: c1, c2, c3. c1 and c2 are connected. c2 and c3 are connected.
      The robot is in c2. c2 has been visited.
      Visit c1 and c3.
    objects: [c1 - place, c2 - place, c3 - place]
    init: ["(connected c1 c2)", "(connected c2 c1)", "(connected c2 c3)", "(connected c3 c2)",
           "(at-robot c2)", "(visited c2)"]
    goal: ["(visited c1)", "(visited c3)"]
  - id: free-all-places
    solved: true
    text: |
      There are 2 places: cell1, cell2. cell1 and cell2 are connected.
      The robot is on cell1 and cell1 has been visited.
      All places should be visited.
    objects: [cell1 - place, cell2 - place]
    init: ["(connected cell1 cell2)", "(connected cell2 cell1)", "(at-robot cell1)", "(visited cell1)"]
    goal: ["(visited cell1)", "(visited cell2)"]
  - id: free-end-up
    solved: true
    text: |
      There are 3 places: x1, x2, x3. x1 and x2 are connected. x1 and x3 are connected.
      The robot is at x1. x1 has been visited.
      In the end x2 and x3 must have been visited.
    objects: [x1 - place, x2 - place, x3 - place]
    init: ["(connected x1 x2)", "(connected x2 x1)", "(connected x1 x3)", "(connected x3 x1)",
           "(at-robot x1)", "(visited x1)"]
    goal: ["(visited x2)", "(visited x3)"]
  - id: free-neighbours
    text: |
      Places: q1, q2, q3. q2 is connected to q1 and q3. The robot starts at q1, which it has visited.
      The robot must visit q3.
    objects: [q1 - place, q2 - place, q3 - place]
    init: ["(connected q1 q2)", "(connected q2 q1)", "(connected q2 q3)", "(connected q3 q2)",
           "(at-robot q1)", "(visited q1)"]
    goal: ["(visited q3)"]
  - id: free-goal-colon
    solved: true
    text: |
      There are 3 places: place_a1, place_a2, place_a3.
      place_a1 and place_a2 are connected. place_a2 and place_a3 are connected.
      The robot is at place_a3. place_a3 has been visited.
      Goal: place_a1 has been visited.
    objects: [place_a1 - place, place_a2 - place, place_a3 - place]
    init: ["(connected place_a1 place_a2)", "(connected place_a2 place_a1)",
           "(connected place_a2 place_a3)", "(connected place_a3 place_a2)", "(at-robot place_a3)",
           "(visited place_a3)"]
    goal: ["(visited place_a1)"]
  - id: free-want
    solved: true
    text: |
      There are 2 places: r1, r2. r1 and r2 are connected. The robot is at r2. r2 has been visited.
      I want r1 visited.
    objects: [r1 - place, r2 - place]
    init: ["(connected r1 r2)", "(connected r2 r1)", "(at-robot r2)", "(visited r2)"]
    goal: ["(visited r1)"]
  - id: free-every
    solved: true
    text: |
      There are 3 places: s1, s2, s3. s1 and s2 are connected. s2 and s3 are connected.
      The robot is at s1. s1 has been visited.
      Every place should be visited.
    objects: [s1 - place, s2 - place, s3 - place]
    init: ["(connected s1 s2)", "(connected s2 s1)", "(connected s2 s3)", "(connected s3 s2)",
           "(at-robot s1)", "(visited s1)"]
    goal: ["(visited s1)", "(visited s2)", "(visited s3)"]
  - id: free-chain
    solved: true
    text: |
      There are 3 places: t1, t2, t3. t1 and t2 are connected, and so are t2 and t3.
      The robot is at t1. t1 has been visited.
      Your goal is that t3 has been visited.
    objects: [t1 - place, t2 - place, t3 - place]
    init: ["(connected t1 t2)", "(connected t2 t1)", "(connected t2 t3)", "(connected t3 t2)",
           "(at-robot t1)", "(visited t1)"]
    goal: ["(visited t3)"]
  - id: plain-unseen-5-places
    solved: true
    text: |
      There are 5 places: place_0, place_1, place_2, place_3, place_4.
      place_0 and place_3 are connected.
      place_3 and place_1 are connected.
      place_1 and place_4 are connected.
      place_4 and place_2 are connected.
      place_2 and place_0 are connected.
      place_3 and place_4 are connected.
      The robot is at place_3.
      place_3 has been visited.
      Your goal is to visit places.
      place_0, place_1, place_2, place_3 and place_4 should be visited.
    objects: [place_0 - place, place_1 - place, place_2 - place, place_3 - place, place_4 - place]
    init: ["(at-robot place_3)", "(connected place_0 place_2)", "(connected place_0 place_3)",
           "(connected place_1 place_3)", "(connected place_1 place_4)", "(connected place_2 place_0)",
           "(connected place_2 place_4)", "(connected place_3 place_0)", "(connected place_3 place_1)",
           "(connected place_3 place_4)", "(connected place_4 place_1)", "(connected place_4 place_2)",
           "(connected place_4 place_3)", "(visited place_3)"]
    goal: ["(visited place_0)", "(visited place_1)", "(visited place_2)", "(visited place_3)",
           "(visited place_4)"]
  - id: plain-unseen-9-places
    solved: true
    text: |
      There are 9 places: place_0, place_1, place_2, place_3, place_4, place_5, place_6, place_7, place_8.
      place_0 and place_1 are connected.
      place_4 and place_1 are connected.
      place_2 and place_1 are connected.
      place_3 and place_0 are connected.
      place_4 and place_3 are connected.
      place_5 and place_4 are connected.
      place_2 and place_5 are connected.
      place_6 and place_3 are connected.
      place_7 and place_4 are connected.
      place_6 and place_7 are connected.
      place_8 and place_7 are connected.
      place_5 and place_8 are connected.
      The robot is at place_4.
      place_4 has been visited.
      Your goal is to visit places.
      place_8, place_0, place_6 and place_2 should be visited.
    objects: [place_0 - place, place_1 - place, place_2 - place, place_3 - place, place_4 - place,
              place_5 - place, place_6 - place, place_7 - place, place_8 - place]
    init: ["(at-robot place_4)", "(connected place_0 place_1)", "(connected place_0 place_3)",
           "(connected place_1 place_0)", "(connected place_1 place_2)", "(connected place_1 place_4)",
           "(connected place_2 place_1)", "(connected place_2 place_5)", "(connected place_3 place_0)",
           "(connected place_3 place_4)", "(connected place_3 place_6)", "(connected place_4 place_1)",
           "(connected place_4 place_3)", "(connected place_4 place_5)", "(connected place_4 place_7)",
           "(connected place_5 place_2)", "(connected place_5 place_4)", "(connected place_5 place_8)",
           "(connected place_6 place_3)", "(connected place_6 place_7)", "(connected place_7 place_4)",
           "(connected place_7 place_6)", "(connected place_7 place_8)", "(connected place_8 place_5)",
           "(connected place_8 place_7)", "(visited place_4)"]
    goal: ["(visited place_0)", "(visited place_2)", "(visited place_6)", "(visited place_8)"]
  - id: free-chat-casual
    text: |
      hey, quick one: there are 4 places, p1, p2, p3 and p4. p1 and p2 are connected, p2 and p3 too,
      and p3 and p4 as well. robot is at p1 right now and p1 is already visited.
      can you get it to visit p3 and p4? thanks
    objects: [p1 - place, p2 - place, p3 - place, p4 - place]
    init: ["(connected p1 p2)", "(connected p2 p1)", "(connected p2 p3)", "(connected p3 p2)",
           "(connected p3 p4)", "(connected p4 p3)", "(at-robot p1)", "(visited p1)"]
    goal: ["(visited p3)", "(visited p4)"]
  - id: free-passive
    text: |
      Four places are given: v1, v2, v3 and v4. v1 is connected with v2 and with v3, and v4 is
      connected with v3. The robot has been placed at v2, and v2 has already been visited.
      It is required that v1 and v4 be visited.
    objects: [v1 - place, v2 - place, v3 - place, v4 - place]
    init: ["(connected v1 v2)", "(connected v2 v1)", "(connected v1 v3)", "(connected v3 v1)",
           "(connected v4 v3)", "(connected v3 v4)", "(at-robot v2)", "(visited v2)"]
    goal: ["(visited v1)", "(visited v4)"]
  - id: free-bullets-edges
    text: |
      - places: g1, g2, g3
      - connections: g1 <-> g2, g2 <-> g3, g3 <-> g1
      - robot: at g3 (already visited)
      - to visit: g1, g2
    objects: [g1 - place, g2 - place, g3 - place]
    init: ["(connected g1 g2)", "(connected g2 g1)", "(connected g2 g3)", "(connected g3 g2)",
           "(connected g3 g1)", "(connected g1 g3)", "(at-robot g3)", "(visited g3)"]
    goal: ["(visited g1)", "(visited g2)"]
  - id: free-operator-log
    text: |
      Map: w1, w2, w3, w4, w5. Links (both ways): w1 w2; w2 w3; w3 w4; w4 w5.
      Robot at w3, w3 visited. Task: visit every place.
    objects: [w1 - place, w2 - place, w3 - place, w4 - place, w5 - place]
    init: ["(connected w1 w2)", "(connected w2 w1)", "(connected w2 w3)", "(connected w3 w2)",
           "(connected w3 w4)", "(connected w4 w3)", "(connected w4 w5)", "(connected w5 w4)",
           "(at-robot w3)", "(visited w3)"]
    goal: ["(visited w1)", "(visited w2)", "(visited w3)", "(visited w4)", "(visited w5)"]
