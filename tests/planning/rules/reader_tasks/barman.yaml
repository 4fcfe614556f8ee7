# Plain tasks in the sentence style of ../shared/bench/llmp/barman/pNN.nl, unseen by the reader, each with
# its true extraction by the IPC conventions the text leaves implicit (see domains/barman/domain.yaml).
domain: barman
tasks:
  - id: plain-unseen-2-cocktails
    text: |
      You have 1 shaker with 3 levels, 3 shot glasses, 3 dispensers for 3 ingredients.
      The shaker and shot glasses are clean, empty, and on the table. Your left and right hands are empty.
      The first ingredient of cocktail1 is ingredient3. The second ingredient of cocktail1 is ingredient2.
      The first ingredient of cocktail2 is ingredient1. The second ingredient of cocktail2 is ingredient2.
      Your goal is to make 2 cocktails.
      shot3 contains cocktail2. shot1 contains cocktail1.
    objects: [cocktail1 - cocktail, cocktail2 - cocktail, dispenser1 - dispenser, dispenser2 - dispenser,
              dispenser3 - dispenser, left - hand, right - hand, ingredient1 - ingredient,
              ingredient2 - ingredient, ingredient3 - ingredient, l0 - level, l1 - level, l2 - level,
              shaker1 - shaker, shot1 - shot, shot2 - shot, shot3 - shot]
    init: ["(clean shaker1)", "(clean shot1)", "(clean shot2)", "(clean shot3)",
           "(cocktail-part1 cocktail1 ingredient3)", "(cocktail-part1 cocktail2 ingredient1)",
           "(cocktail-part2 cocktail1 ingredient2)", "(cocktail-part2 cocktail2 ingredient2)",
           "(dispenses dispenser1 ingredient1)", "(dispenses dispenser2 ingredient2)",
           "(dispenses dispenser3 ingredient3)", "(empty shaker1)", "(empty shot1)", "(empty shot2)",
           "(empty shot3)", "(handempty left)", "(handempty right)", "(next l0 l1)", "(next l1 l2)",
           "(ontable shaker1)", "(ontable shot1)", "(ontable shot2)", "(ontable shot3)",
           "(shaker-empty-level shaker1 l0)", "(shaker-level shaker1 l0)"]
    goal: ["(contains shot1 cocktail1)", "(contains shot3 cocktail2)"]
  - id: plain-unseen-4-levels
    solved: true
    text: |
      You have 1 shaker with 4 levels, 5 shot glasses, 4 dispensers for 4 ingredients.
      The shaker and shot glasses are clean, empty, and on the table. Your left and right hands are empty.
      The first ingredient of cocktail1 is ingredient4. The second ingredient of cocktail1 is ingredient1.
      The first ingredient of cocktail2 is ingredient2. The second ingredient of cocktail2 is ingredient4.
      The first ingredient of cocktail3 is ingredient3. The second ingredient of cocktail3 is ingredient1.
      The first ingredient of cocktail4 is ingredient1. The second ingredient of cocktail4 is ingredient2.
      Your goal is to make 4 cocktails.
      shot1 contains cocktail3. shot2 contains cocktail1. shot3 contains cocktail4. shot4 contains cocktail2.
    objects: [cocktail1 - cocktail, cocktail2 - cocktail, cocktail3 - cocktail, cocktail4 - cocktail,
              dispenser1 - dispenser, dispenser2 - dispenser, dispenser3 - dispenser, dispenser4 - dispenser,
              left - hand, right - hand, ingredient1 - ingredient, ingredient2 - ingredient,
              ingredient3 - ingredient, ingredient4 - ingredient, l0 - level, l1 - level, l2 - level,
              l3 - level, shaker1 - shaker, shot1 - shot, shot2 - shot, shot3 - shot, shot4 - shot,
              shot5 - shot]
    init: ["(clean shaker1)", "(clean shot1)", "(clean shot2)", "(clean shot3)", "(clean shot4)",
           "(clean shot5)", "(cocktail-part1 cocktail1 ingredient4)",
           "(cocktail-part1 cocktail2 ingredient2)", "(cocktail-part1 cocktail3 ingredient3)",
           "(cocktail-part1 cocktail4 ingredient1)", "(cocktail-part2 cocktail1 ingredient1)",
           "(cocktail-part2 cocktail2 ingredient4)", "(cocktail-part2 cocktail3 ingredient1)",
           "(cocktail-part2 cocktail4 ingredient2)", "(dispenses dispenser1 ingredient1)",
           "(dispenses dispenser2 ingredient2)", "(dispenses dispenser3 ingredient3)",
           "(dispenses dispenser4 ingredient4)", "(empty shaker1)", "(empty shot1)", "(empty shot2)",
           "(empty shot3)", "(empty shot4)", "(empty shot5)", "(handempty left)", "(handempty right)",
           "(next l0 l1)", "(next l1 l2)", "(next l2 l3)", "(ontable shaker1)", "(ontable shot1)",
           "(ontable shot2)", "(ontable shot3)", "(ontable shot4)", "(ontable shot5)",
           "(shaker-empty-level shaker1 l0)", "(shaker-level shaker1 l0)"]
    goal: ["(contains shot1 cocktail3)", "(contains shot2 cocktail1)", "(contains shot3 cocktail4)",
           "(contains shot4 cocktail2)"]
  - id: plain-unseen-7-shots
    solved: true
    text: |
      You have 1 shaker with 3 levels, 7 shot glasses, 3 dispensers for 3 ingredients.
      The shaker and shot glasses are clean, empty, and on the table. Your left and right hands are empty.
      The first ingredient of cocktail1 is ingredient1. The second ingredient of cocktail1 is ingredient2.
      The first ingredient of cocktail2 is ingredient3. The second ingredient of cocktail2 is ingredient1.
      The first ingredient of cocktail3 is ingredient2. The second ingredient of cocktail3 is ingredient3.
      The first ingredient of cocktail4 is ingredient3. The second ingredient of cocktail4 is ingredient2.
      The first ingredient of cocktail5 is ingredient2. The second ingredient of cocktail5 is ingredient1.
      The first ingredient of cocktail6 is ingredient1. The second ingredient of cocktail6 is ingredient3.
      Your goal is to make 6 cocktails.
      shot1 contains cocktail4. shot2 contains cocktail6. shot3 contains cocktail1. shot4 contains cocktail5. shot5 contains cocktail2. shot6 contains cocktail3.
    objects: [cocktail1 - cocktail, cocktail2 - cocktail, cocktail3 - cocktail, cocktail4 - cocktail,
              cocktail5 - cocktail, cocktail6 - cocktail, dispenser1 - dispenser, dispenser2 - dispenser,
              dispenser3 - dispenser, left - hand, right - hand, ingredient1 - ingredient,
              ingredient2 - ingredient, ingredient3 - ingredient, l0 - level, l1 - level, l2 - level,
              shaker1 - shaker, shot1 - shot, shot2 - shot, shot3 - shot, shot4 - shot, shot5 - shot,
              shot6 - shot, shot7 - shot]
    init: ["(clean shaker1)", "(clean shot1)", "(clean shot2)", "(clean shot3)", "(clean shot4)",
           "(clean shot5)", "(clean shot6)", "(clean shot7)", "(cocktail-part1 cocktail1 ingredient1)",
           "(cocktail-part1 cocktail2 ingredient3)", "(cocktail-part1 cocktail3 ingredient2)",
           "(cocktail-part1 cocktail4 ingredient3)", "(cocktail-part1 cocktail5 ingredient2)",
           "(cocktail-part1 cocktail6 ingredient1)", "(cocktail-part2 cocktail1 ingredient2)",
           "(cocktail-part2 cocktail2 ingredient1)", "(cocktail-part2 cocktail3 ingredient3)",
           "(cocktail-part2 cocktail4 ingredient2)", "(cocktail-part2 cocktail5 ingredient1)",
           "(cocktail-part2 cocktail6 ingredient3)", "(dispenses dispenser1 ingredient1)",
           "(dispenses dispenser2 ingredient2)", "(dispenses dispenser3 ingredient3)", "(empty shaker1)",
           "(empty shot1)", "(empty shot2)", "(empty shot3)", "(empty shot4)", "(empty shot5)",
           "(empty shot6)", "(empty shot7)", "(handempty left)", "(handempty right)", "(next l0 l1)",
           "(next l1 l2)", "(ontable shaker1)", "(ontable shot1)", "(ontable shot2)", "(ontable shot3)",
           "(ontable shot4)", "(ontable shot5)", "(ontable shot6)", "(ontable shot7)",
           "(shaker-empty-level shaker1 l0)", "(shaker-level shaker1 l0)"]
    goal: ["(contains shot1 cocktail4)", "(contains shot2 cocktail6)", "(contains shot3 cocktail1)",
           "(contains shot4 cocktail5)", "(contains shot5 cocktail2)", "(contains shot6 cocktail3)"]
