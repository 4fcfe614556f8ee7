# Plain tasks in the sentence style of ../shared/bench/llmp/tyreworld/pNN.nl, unseen by the reader, each with
# its true extraction by the IPC conventions the text leaves implicit (see domains/tyreworld/domain.yaml).
domain: tyreworld
tasks:
  - id: plain-unseen-2-hubs
    solved: true
    text: |
      You have a jack, a pump, a wrench, a boot, 2 hubs, 2 nuts, 2 flat tyres, and 2 intact tyres.
      The jack, pump, wrench, and intact tyres are in the boot.
      The boot is unlocked but is closed.
      The intact tyres are not inflated.
      The flat tyres are on the hubs.
      The hubs are on the ground.
      The nuts are tight on the hubs.
      The hubs are fastened.
      Your goal is to replace flat tyres with intact tyres on the hubs. Intact tyres should be inflated. The nuts should be tight on the hubs. The flat tyres, wrench, jack, and pump should be in the boot. The boot should be closed.
    objects: [boot - container, the-hub1 - hub, the-hub2 - hub, nuts1 - nut, nuts2 - nut, r1 - wheel,
              r2 - wheel, w1 - wheel, w2 - wheel]
    init: ["(closed boot)", "(fastened the-hub1)", "(fastened the-hub2)", "(in jack boot)", "(in pump boot)",
           "(in r1 boot)", "(in r2 boot)", "(in wrench boot)", "(intact r1)", "(intact r2)",
           "(not-inflated r1)", "(not-inflated r2)", "(on w1 the-hub1)", "(on w2 the-hub2)",
           "(on-ground the-hub1)", "(on-ground the-hub2)", "(tight nuts1 the-hub1)", "(tight nuts2 the-hub2)",
           "(unlocked boot)"]
    goal: ["(closed boot)", "(in jack boot)", "(in pump boot)", "(in w1 boot)", "(in w2 boot)",
           "(in wrench boot)", "(inflated r1)", "(inflated r2)", "(on r1 the-hub1)", "(on r2 the-hub2)",
           "(tight nuts1 the-hub1)", "(tight nuts2 the-hub2)"]
  - id: plain-unseen-11-hubs
    solved: true
    text: |
      You have a jack, a pump, a wrench, a boot, 11 hubs, 11 nuts, 11 flat tyres, and 11 intact tyres.
      The jack, pump, wrench, and intact tyres are in the boot.
      The boot is unlocked but is closed.
      The intact tyres are not inflated.
      The flat tyres are on the hubs.
      The hubs are on the ground.
      The nuts are tight on the hubs.
      The hubs are fastened.
      Your goal is to replace flat tyres with intact tyres on the hubs. Intact tyres should be inflated. The nuts should be tight on the hubs. The flat tyres, wrench, jack, and pump should be in the boot. The boot should be closed.
    objects: [boot - container, the-hub1 - hub, the-hub2 - hub, the-hub3 - hub, the-hub4 - hub,
              the-hub5 - hub, the-hub6 - hub, the-hub7 - hub, the-hub8 - hub, the-hub9 - hub, the-hub10 - hub,
              the-hub11 - hub, nuts1 - nut, nuts2 - nut, nuts3 - nut, nuts4 - nut, nuts5 - nut, nuts6 - nut,
              nuts7 - nut, nuts8 - nut, nuts9 - nut, nuts10 - nut, nuts11 - nut, r1 - wheel, r2 - wheel,
              r3 - wheel, r4 - wheel, r5 - wheel, r6 - wheel, r7 - wheel, r8 - wheel, r9 - wheel, r10 - wheel,
              r11 - wheel, w1 - wheel, w2 - wheel, w3 - wheel, w4 - wheel, w5 - wheel, w6 - wheel, w7 - wheel,
              w8 - wheel, w9 - wheel, w10 - wheel, w11 - wheel]
    init: ["(closed boot)", "(fastened the-hub1)", "(fastened the-hub2)", "(fastened the-hub3)",
           "(fastened the-hub4)", "(fastened the-hub5)", "(fastened the-hub6)", "(fastened the-hub7)",
           "(fastened the-hub8)", "(fastened the-hub9)", "(fastened the-hub10)", "(fastened the-hub11)",
           "(in jack boot)", "(in pump boot)", "(in r1 boot)", "(in r2 boot)", "(in r3 boot)", "(in r4 boot)",
           "(in r5 boot)", "(in r6 boot)", "(in r7 boot)", "(in r8 boot)", "(in r9 boot)", "(in r10 boot)",
           "(in r11 boot)", "(in wrench boot)", "(intact r1)", "(intact r2)", "(intact r3)", "(intact r4)",
           "(intact r5)", "(intact r6)", "(intact r7)", "(intact r8)", "(intact r9)", "(intact r10)",
           "(intact r11)", "(not-inflated r1)", "(not-inflated r2)", "(not-inflated r3)", "(not-inflated r4)",
           "(not-inflated r5)", "(not-inflated r6)", "(not-inflated r7)", "(not-inflated r8)",
           "(not-inflated r9)", "(not-inflated r10)", "(not-inflated r11)", "(on w1 the-hub1)",
           "(on w2 the-hub2)", "(on w3 the-hub3)", "(on w4 the-hub4)", "(on w5 the-hub5)", "(on w6 the-hub6)",
           "(on w7 the-hub7)", "(on w8 the-hub8)", "(on w9 the-hub9)", "(on w10 the-hub10)",
           "(on w11 the-hub11)", "(on-ground the-hub1)", "(on-ground the-hub2)", "(on-ground the-hub3)",
           "(on-ground the-hub4)", "(on-ground the-hub5)", "(on-ground the-hub6)", "(on-ground the-hub7)",
           "(on-ground the-hub8)", "(on-ground the-hub9)", "(on-ground the-hub10)", "(on-ground the-hub11)",
           "(tight nuts1 the-hub1)", "(tight nuts2 the-hub2)", "(tight nuts3 the-hub3)",
           "(tight nuts4 the-hub4)", "(tight nuts5 the-hub5)", "(tight nuts6 the-hub6)",
           "(tight nuts7 the-hub7)", "(tight nuts8 the-hub8)", "(tight nuts9 the-hub9)",
           "(tight nuts10 the-hub10)", "(tight nuts11 the-hub11)", "(unlocked boot)"]
    goal: ["(closed boot)", "(in jack boot)", "(in pump boot)", "(in w1 boot)", "(in w2 boot)",
           "(in w3 boot)", "(in w4 boot)", "(in w5 boot)", "(in w6 boot)", "(in w7 boot)", "(in w8 boot)",
           "(in w9 boot)", "(in w10 boot)", "(in w11 boot)", "(in wrench boot)", "(inflated r1)",
           "(inflated r2)", "(inflated r3)", "(inflated r4)", "(inflated r5)", "(inflated r6)",
           "(inflated r7)", "(inflated r8)", "(inflated r9)", "(inflated r10)", "(inflated r11)",
           "(on r1 the-hub1)", "(on r2 the-hub2)", "(on r3 the-hub3)", "(on r4 the-hub4)", "(on r5 the-hub5)",
           "(on r6 the-hub6)", "(on r7 the-hub7)", "(on r8 the-hub8)", "(on r9 the-hub9)",
           "(on r10 the-hub10)", "(on r11 the-hub11)", "(tight nuts1 the-hub1)", "(tight nuts2 the-hub2)",
           "(tight nuts3 the-hub3)", "(tight nuts4 the-hub4)", "(tight nuts5 the-hub5)",
           "(tight nuts6 the-hub6)", "(tight nuts7 the-hub7)", "(tight nuts8 the-hub8)",
           "(tight nuts9 the-hub9)", "(tight nuts10 the-hub10)", "(tight nuts11 the-hub11)"]
  - id: plain-unseen-4-hubs-inflated
    solved: true
    text: |
      You have a jack, a pump, a wrench, a boot, 4 hubs, 4 nuts, 4 flat tyres, and 4 intact tyres.
      The jack, pump, wrench, and intact tyres are in the boot.
      The boot is unlocked but is closed.
      The intact tyres are inflated.
      The flat tyres are on the hubs.
      The hubs are on the ground.
      The nuts are tight on the hubs.
      The hubs are fastened.
      Your goal is to replace flat tyres with intact tyres on the hubs. Intact tyres should be inflated. The nuts should be tight on the hubs. The flat tyres, wrench, jack, and pump should be in the boot. The boot should be closed.
    objects: [boot - container, the-hub1 - hub, the-hub2 - hub, the-hub3 - hub, the-hub4 - hub, nuts1 - nut,
              nuts2 - nut, nuts3 - nut, nuts4 - nut, r1 - wheel, r2 - wheel, r3 - wheel, r4 - wheel,
              w1 - wheel, w2 - wheel, w3 - wheel, w4 - wheel]
    init: ["(closed boot)", "(fastened the-hub1)", "(fastened the-hub2)", "(fastened the-hub3)",
           "(fastened the-hub4)", "(in jack boot)", "(in pump boot)", "(in r1 boot)", "(in r2 boot)",
           "(in r3 boot)", "(in r4 boot)", "(in wrench boot)", "(inflated r1)", "(inflated r2)",
           "(inflated r3)", "(inflated r4)", "(intact r1)", "(intact r2)", "(intact r3)", "(intact r4)",
           "(on w1 the-hub1)", "(on w2 the-hub2)", "(on w3 the-hub3)", "(on w4 the-hub4)",
           "(on-ground the-hub1)", "(on-ground the-hub2)", "(on-ground the-hub3)", "(on-ground the-hub4)",
           "(tight nuts1 the-hub1)", "(tight nuts2 the-hub2)", "(tight nuts3 the-hub3)",
           "(tight nuts4 the-hub4)", "(unlocked boot)"]
    goal: ["(closed boot)", "(in jack boot)", "(in pump boot)", "(in w1 boot)", "(in w2 boot)",
           "(in w3 boot)", "(in w4 boot)", "(in wrench boot)", "(inflated r1)", "(inflated r2)",
           "(inflated r3)", "(inflated r4)", "(on r1 the-hub1)", "(on r2 the-hub2)", "(on r3 the-hub3)",
           "(on r4 the-hub4)", "(tight nuts1 the-hub1)", "(tight nuts2 the-hub2)", "(tight nuts3 the-hub3)",
           "(tight nuts4 the-hub4)"]
