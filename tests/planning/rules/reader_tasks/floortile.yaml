# Plain tasks in the sentence style of ../shared/bench/llmp/floortile/pNN.nl, unseen by the reader, each with
# its true extraction by the IPC conventions the text leaves implicit (see domains/floortile/domain.yaml).
domain: floortile
tasks:
  - id: plain-unseen-3x3-one-robot
    solved: true
    text: |
      You have 3 rows and 3 columns of unpainted floor tiles.
      tile_0-1 tile_0-2 tile_0-3
      tile_1-1 tile_1-2 tile_1-3
      tile_2-1 tile_2-2 tile_2-3
      You have 1 robot.
      Each robot can paint in color white or black.
      robot1 is at tile_0-2.
      Your goal is to paint the grid in the following pattern:
      tile_1-1 is white; tile_1-2 is black; tile_1-3 is white; tile_2-1 is black; tile_2-2 is white; tile_2-3 is black.
    objects: [black - color, white - color, robot1 - robot, tile_0-1 - tile, tile_0-2 - tile, tile_0-3 - tile,
              tile_1-1 - tile, tile_1-2 - tile, tile_1-3 - tile, tile_2-1 - tile, tile_2-2 - tile,
              tile_2-3 - tile]
    init: ["(available-color black)", "(available-color white)", "(clear tile_0-1)", "(clear tile_0-3)",
           "(clear tile_1-1)", "(clear tile_1-2)", "(clear tile_1-3)", "(clear tile_2-1)", "(clear tile_2-2)",
           "(clear tile_2-3)", "(down tile_0-1 tile_1-1)", "(down tile_0-2 tile_1-2)",
           "(down tile_0-3 tile_1-3)", "(down tile_1-1 tile_2-1)", "(down tile_1-2 tile_2-2)",
           "(down tile_1-3 tile_2-3)", "(left tile_0-1 tile_0-2)", "(left tile_0-2 tile_0-3)",
           "(left tile_1-1 tile_1-2)", "(left tile_1-2 tile_1-3)", "(left tile_2-1 tile_2-2)",
           "(left tile_2-2 tile_2-3)", "(right tile_0-2 tile_0-1)", "(right tile_0-3 tile_0-2)",
           "(right tile_1-2 tile_1-1)", "(right tile_1-3 tile_1-2)", "(right tile_2-2 tile_2-1)",
           "(right tile_2-3 tile_2-2)", "(robot-at robot1 tile_0-2)", "(robot-has robot1 white)",
           "(up tile_1-1 tile_0-1)", "(up tile_1-2 tile_0-2)", "(up tile_1-3 tile_0-3)",
           "(up tile_2-1 tile_1-1)", "(up tile_2-2 tile_1-2)", "(up tile_2-3 tile_1-3)"]
    goal: ["(painted tile_1-1 white)", "(painted tile_1-2 black)", "(painted tile_1-3 white)",
           "(painted tile_2-1 black)", "(painted tile_2-2 white)", "(painted tile_2-3 black)"]
  - id: plain-unseen-4x4
    solved: true
    text: |
      You have 4 rows and 4 columns of unpainted floor tiles.
      tile_0-1 tile_0-2 tile_0-3 tile_0-4
      tile_1-1 tile_1-2 tile_1-3 tile_1-4
      tile_2-1 tile_2-2 tile_2-3 tile_2-4
      tile_3-1 tile_3-2 tile_3-3 tile_3-4
      You have 2 robots.
      Each robot can paint in color white or black.
      robot1 is at tile_3-2.
      robot2 is at tile_0-4.
      Your goal is to paint the grid in the following pattern:
      tile_1-1 is white; tile_1-2 is black; tile_1-3 is white; tile_1-4 is black; tile_2-1 is black; tile_2-2 is white; tile_2-3 is black; tile_2-4 is white; tile_3-1 is white; tile_3-2 is black; tile_3-3 is white; tile_3-4 is black.
    objects: [black - color, white - color, robot1 - robot, robot2 - robot, tile_0-1 - tile, tile_0-2 - tile,
              tile_0-3 - tile, tile_0-4 - tile, tile_1-1 - tile, tile_1-2 - tile, tile_1-3 - tile,
              tile_1-4 - tile, tile_2-1 - tile, tile_2-2 - tile, tile_2-3 - tile, tile_2-4 - tile,
              tile_3-1 - tile, tile_3-2 - tile, tile_3-3 - tile, tile_3-4 - tile]
    init: ["(available-color black)", "(available-color white)", "(clear tile_0-1)", "(clear tile_0-2)",
           "(clear tile_0-3)", "(clear tile_1-1)", "(clear tile_1-2)", "(clear tile_1-3)", "(clear tile_1-4)",
           "(clear tile_2-1)", "(clear tile_2-2)", "(clear tile_2-3)", "(clear tile_2-4)", "(clear tile_3-1)",
           "(clear tile_3-3)", "(clear tile_3-4)", "(down tile_0-1 tile_1-1)", "(down tile_0-2 tile_1-2)",
           "(down tile_0-3 tile_1-3)", "(down tile_0-4 tile_1-4)", "(down tile_1-1 tile_2-1)",
           "(down tile_1-2 tile_2-2)", "(down tile_1-3 tile_2-3)", "(down tile_1-4 tile_2-4)",
           "(down tile_2-1 tile_3-1)", "(down tile_2-2 tile_3-2)", "(down tile_2-3 tile_3-3)",
           "(down tile_2-4 tile_3-4)", "(left tile_0-1 tile_0-2)", "(left tile_0-2 tile_0-3)",
           "(left tile_0-3 tile_0-4)", "(left tile_1-1 tile_1-2)", "(left tile_1-2 tile_1-3)",
           "(left tile_1-3 tile_1-4)", "(left tile_2-1 tile_2-2)", "(left tile_2-2 tile_2-3)",
           "(left tile_2-3 tile_2-4)", "(left tile_3-1 tile_3-2)", "(left tile_3-2 tile_3-3)",
           "(left tile_3-3 tile_3-4)", "(right tile_0-2 tile_0-1)", "(right tile_0-3 tile_0-2)",
           "(right tile_0-4 tile_0-3)", "(right tile_1-2 tile_1-1)", "(right tile_1-3 tile_1-2)",
           "(right tile_1-4 tile_1-3)", "(right tile_2-2 tile_2-1)", "(right tile_2-3 tile_2-2)",
           "(right tile_2-4 tile_2-3)", "(right tile_3-2 tile_3-1)", "(right tile_3-3 tile_3-2)",
           "(right tile_3-4 tile_3-3)", "(robot-at robot1 tile_3-2)", "(robot-at robot2 tile_0-4)",
           "(robot-has robot1 white)", "(robot-has robot2 black)", "(up tile_1-1 tile_0-1)",
           "(up tile_1-2 tile_0-2)", "(up tile_1-3 tile_0-3)", "(up tile_1-4 tile_0-4)",
           "(up tile_2-1 tile_1-1)", "(up tile_2-2 tile_1-2)", "(up tile_2-3 tile_1-3)",
           "(up tile_2-4 tile_1-4)", "(up tile_3-1 tile_2-1)", "(up tile_3-2 tile_2-2)",
           "(up tile_3-3 tile_2-3)", "(up tile_3-4 tile_2-4)"]
    goal: ["(painted tile_1-1 white)", "(painted tile_1-2 black)", "(painted tile_1-3 white)",
           "(painted tile_1-4 black)", "(painted tile_2-1 black)", "(painted tile_2-2 white)",
           "(painted tile_2-3 black)", "(painted tile_2-4 white)", "(painted tile_3-1 white)",
           "(painted tile_3-2 black)", "(painted tile_3-3 white)", "(painted tile_3-4 black)"]
  - id: plain-unseen-5x2-stripes
    solved: true
    text: |
      You have 5 rows and 2 columns of unpainted floor tiles.
      tile_0-1 tile_0-2
      tile_1-1 tile_1-2
      tile_2-1 tile_2-2
      tile_3-1 tile_3-2
      tile_4-1 tile_4-2
      You have 2 robots.
      Each robot can paint in color white or black.
      robot2 is at tile_2-1.
      robot1 is at tile_0-2.
      Your goal is to paint the grid in the following pattern:
      tile_1-1 is white; tile_1-2 is black; tile_2-1 is white; tile_2-2 is black; tile_3-1 is white; tile_3-2 is black; tile_4-1 is white; tile_4-2 is black.
    objects: [black - color, white - color, robot1 - robot, robot2 - robot, tile_0-1 - tile, tile_0-2 - tile,
              tile_1-1 - tile, tile_1-2 - tile, tile_2-1 - tile, tile_2-2 - tile, tile_3-1 - tile,
              tile_3-2 - tile, tile_4-1 - tile, tile_4-2 - tile]
    init: ["(available-color black)", "(available-color white)", "(clear tile_0-1)", "(clear tile_1-1)",
           "(clear tile_1-2)", "(clear tile_2-2)", "(clear tile_3-1)", "(clear tile_3-2)", "(clear tile_4-1)",
           "(clear tile_4-2)", "(down tile_0-1 tile_1-1)", "(down tile_0-2 tile_1-2)",
           "(down tile_1-1 tile_2-1)", "(down tile_1-2 tile_2-2)", "(down tile_2-1 tile_3-1)",
           "(down tile_2-2 tile_3-2)", "(down tile_3-1 tile_4-1)", "(down tile_3-2 tile_4-2)",
           "(left tile_0-1 tile_0-2)", "(left tile_1-1 tile_1-2)", "(left tile_2-1 tile_2-2)",
           "(left tile_3-1 tile_3-2)", "(left tile_4-1 tile_4-2)", "(right tile_0-2 tile_0-1)",
           "(right tile_1-2 tile_1-1)", "(right tile_2-2 tile_2-1)", "(right tile_3-2 tile_3-1)",
           "(right tile_4-2 tile_4-1)", "(robot-at robot1 tile_0-2)", "(robot-at robot2 tile_2-1)",
           "(robot-has robot1 white)", "(robot-has robot2 black)", "(up tile_1-1 tile_0-1)",
           "(up tile_1-2 tile_0-2)", "(up tile_2-1 tile_1-1)", "(up tile_2-2 tile_1-2)",
           "(up tile_3-1 tile_2-1)", "(up tile_3-2 tile_2-2)", "(up tile_4-1 tile_3-1)",
           "(up tile_4-2 tile_3-2)"]
    goal: ["(painted tile_1-1 white)", "(painted tile_1-2 black)", "(painted tile_2-1 white)",
           "(painted tile_2-2 black)", "(painted tile_3-1 white)", "(painted tile_3-2 black)",
           "(painted tile_4-1 white)", "(painted tile_4-2 black)"]
