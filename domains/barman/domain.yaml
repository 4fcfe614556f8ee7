id: barman
title: Barman
description: >
  A robot bartender with two hands (left and right) mixes cocktails with one shaker and a
  set of shot glasses. It fills shot glasses from ingredient dispensers, pours them into the
  shaker, shakes the two ingredients of a recipe into the cocktail and pours the cocktail
  into clean shot glasses. A container must be held to be used, and filling, cleaning and
  shaking need the other hand free. Used glasses must be cleaned before they take another
  drink, and the shaker has fill levels (l0 is empty) that go up with each shot poured in and
  down with each shot poured out. Tasks name the recipes and which shot glass should end up
  containing which cocktail; unless told otherwise, the shaker and glasses start clean,
  empty and on the table, dispenserN dispenses ingredientN, and levels l0, l1, l2 follow each
  other with l0 the shaker's empty level.
planner:
  config: lama-first

types:
  hand:
    meaning: one of the robot's two hands, named left and right
    nouns: [hand, hands]
  level:
    meaning: a fill level of the shaker; l0 is empty, each next level holds one shot more
    nouns: [level, levels]
    chain: "{1} is the level after {0}"
  beverage:
    meaning: anything a container can hold, an ingredient or a cocktail
    nouns: [beverage, beverages, drink, drinks]
  dispenser:
    meaning: a tap that dispenses one ingredient into a shot glass
    nouns: [dispenser, dispensers]
  container:
    meaning: a vessel the robot can hold, a shot glass or a shaker
    nouns: [container, containers]
  ingredient:
    meaning: a basic drink from a dispenser, part of cocktail recipes
    nouns: [ingredient, ingredients]
  cocktail:
    meaning: a mixed drink made by shaking its first and second ingredient together
    nouns: [cocktail, cocktails]
  shot:
    meaning: a shot glass, filled at a dispenser or from the shaker
    nouns: [shot glass, shot glasses, shot, shots]
  shaker:
    meaning: the cocktail shaker in which ingredients are mixed
    nouns: [shaker, shakers]

predicates:
  ontable:
    meaning: "{0} stands on the table"
    templates: ["{0} is on the table", "{0} are on the table"]
  holding:
    meaning: "hand {0} holds {1}"
    templates: ["your {0} hand is holding {1}", "the {0} hand holds {1}", "{0} is holding {1}"]
  handempty:
    meaning: "hand {0} holds nothing"
    # "Your left and right hands are empty" lists the hands by name before the plural noun.
    templates:
      - "your {0} hand is empty"
      - "the {0} hand is empty"
      - "{0} hand is empty"
      - "your {0} hands are empty"
      - "the {0} hands are empty"
  empty:
    meaning: "{0} holds no drink"
    templates: ["{0} is empty", "{0} are empty"]
  contains:
    meaning: "{0} holds the drink {1}"
    templates: ["{0} contains {1}"]
  clean:
    meaning: "{0} is clean, with no residue of an earlier drink"
    templates: ["{0} is clean", "{0} are clean"]
  used:
    meaning: "{0} has held {1} and is dirty with it until cleaned"
    templates: ["{0} has been used for {1}", "{0} has contained {1} before"]
  dispenses:
    meaning: "dispenser {0} pours ingredient {1}"
    templates: ["{0} dispenses {1}", "{0} is the dispenser for {1}"]
    # "3 dispensers for 3 ingredients": dispenser1 dispenses ingredient1, and so on.
    count_templates: ["{0} for {1}"]
  shaker-empty-level:
    meaning: "{1} is the level of {0} when it is empty"
    templates: ["the empty level of {0} is {1}", "{0} is empty at level {1}"]
  shaker-level:
    meaning: "{0} is currently filled to level {1}"
    templates: ["{0} is at level {1}", "the level of {0} is {1}"]
  next:
    meaning: "level {1} is one shot fuller than level {0}"
    templates: ["{1} is the level after {0}", "level {1} comes after level {0}"]
  unshaked:
    meaning: "{0} holds ingredients that have not been shaken yet"
    templates: ["{0} is unshaked", "{0} has not been shaken"]
  shaked:
    meaning: "{0} holds a cocktail that has been shaken"
    templates: ["{0} is shaked", "{0} has been shaken"]
  cocktail-part1:
    meaning: "the first ingredient of cocktail {0} is {1}"
    templates: ["the first ingredient of {0} is {1}"]
  cocktail-part2:
    meaning: "the second ingredient of cocktail {0} is {1}"
    templates: ["the second ingredient of {0} is {1}"]

actions:
  grasp:
    meaning: pick a container up from the table with an empty hand
    template: "grasp {1} with the {0} hand"
  leave:
    meaning: put a held container down on the table
    template: "put {1} down on the table from the {0} hand"
  fill-shot:
    meaning: fill a held clean empty shot glass at a dispenser, the other hand free
    template: "fill {0} with {1} from {4}, holding it in the {2} hand with the {3} hand free"
  refill-shot:
    meaning: refill a held empty shot glass with the ingredient it held before
    template: "refill {0} with {1} from {4}, holding it in the {2} hand with the {3} hand free"
  empty-shot:
    meaning: pour the drink out of a held shot glass
    template: "empty {2} out of {1} held in the {0} hand"
  clean-shot:
    meaning: wash a held empty shot glass, the other hand free
    template: "clean {1} out of {0}, holding it in the {2} hand with the {3} hand free"
  pour-shot-to-clean-shaker:
    meaning: pour a held shot glass of an ingredient into the clean empty shaker
    template: "pour {1} from {0} in the {3} hand into the clean shaker {2}, raising it from {4} to {5}"
  pour-shot-to-used-shaker:
    meaning: pour a held shot glass of an ingredient into the unshaken shaker
    template: "pour {1} from {0} in the {3} hand into the used shaker {2}, raising it from {4} to {5}"
  empty-shaker:
    meaning: throw away the shaken cocktail in a held shaker
    template: "empty {2} out of {1} held in the {0} hand, from level {3} to {4}"
  clean-shaker:
    meaning: wash a held empty shaker, the other hand free
    template: "clean {2}, holding it in the {0} hand with the {1} hand free"
  shake:
    meaning: shake the two recipe ingredients in a held shaker into the cocktail
    template: "shake {0} from {1} and {2} in {3}, holding it in the {4} hand with the {5} hand free"
  pour-shaker-to-shot:
    meaning: pour one shot of the shaken cocktail into a clean empty shot glass
    template: "pour {0} from {3} in the {2} hand into {1}, lowering it from {4} to {5}"

# Unless the text says otherwise a shaker is empty at l0 and starts there (not when it holds a drink).
defaults:
  init:
    - "the empty level of every shaker is l0"
    - {states: "the level of every shaker is l0", unless: [contains]}

example:
  task: |
    You have 1 shaker with 3 levels, 2 shot glasses, 3 dispensers for 3 ingredients.
    The shaker and shot glasses are clean, empty, and on the table. Your left and right hands are empty.
    The first ingredient of cocktail1 is ingredient2. The second ingredient of cocktail1 is ingredient3.
    Your goal is to make 1 cocktails.
    shot2 contains cocktail1.
  extraction:
    objects:
      - {name: shaker1, type: shaker}
      - {name: left, type: hand}
      - {name: right, type: hand}
      - {name: shot1, type: shot}
      - {name: shot2, type: shot}
      - {name: ingredient1, type: ingredient}
      - {name: ingredient2, type: ingredient}
      - {name: ingredient3, type: ingredient}
      - {name: cocktail1, type: cocktail}
      - {name: dispenser1, type: dispenser}
      - {name: dispenser2, type: dispenser}
      - {name: dispenser3, type: dispenser}
      - {name: l0, type: level}
      - {name: l1, type: level}
      - {name: l2, type: level}
    init:
      - {predicate: ontable, args: [shaker1]}
      - {predicate: ontable, args: [shot1]}
      - {predicate: ontable, args: [shot2]}
      - {predicate: dispenses, args: [dispenser1, ingredient1]}
      - {predicate: dispenses, args: [dispenser2, ingredient2]}
      - {predicate: dispenses, args: [dispenser3, ingredient3]}
      - {predicate: clean, args: [shaker1]}
      - {predicate: clean, args: [shot1]}
      - {predicate: clean, args: [shot2]}
      - {predicate: empty, args: [shaker1]}
      - {predicate: empty, args: [shot1]}
      - {predicate: empty, args: [shot2]}
      - {predicate: handempty, args: [left]}
      - {predicate: handempty, args: [right]}
      - {predicate: shaker-empty-level, args: [shaker1, l0]}
      - {predicate: shaker-level, args: [shaker1, l0]}
      - {predicate: next, args: [l0, l1]}
      - {predicate: next, args: [l1, l2]}
      - {predicate: cocktail-part1, args: [cocktail1, ingredient2]}
      - {predicate: cocktail-part2, args: [cocktail1, ingredient3]}
    goal:
      - {predicate: contains, args: [shot2, cocktail1]}
