# The IPC schedule domain (../shared/bench/ipc-classical/schedule: typed, machines and surfaces as
# constants), its drafted glossary with these templates and type nouns reworded by hand; see
# hanoi.yaml for the format.
suite: schedule
nouns:
  ashape: [shape, shapes]
  anorient: [orientation, orientations]
  colour: [colour, colours]
  width: [width, widths]
  part: [part, parts]
templates:
  painted: ["{0} is painted {1}"]
  has-hole: ["{0} has a hole of width {1} oriented {2}"]
  has-paint: ["{0} has {1} paint"]
  has-bit: ["{0} has a bit of width {1}"]
  can-orient: ["{0} can orient {1}"]
tasks:
  - problem: p01
    style: typed lists, attributes as "has a ... of" and possessives, lists in both slots
    solved: true
    text: |
      The parts are a0 and b0. oblong is a shape. The colours are blue, yellow, red and black.
      The widths are one, two and three. The orientations are back and front.
      a0's shape is oblong. b0's shape is oblong.
      a0 and b0 have a surface condition of smooth.
      a0 is painted black and b0 is painted red.
      a0 and b0 have a hole of width one oriented front.
      a0 and b0 have a temperature of cold.
      The drill-press and the punch can orient back and front.
      The immersion-painter and the spray-painter have yellow, blue, black and red paint.
      The drill-press and the punch have a bit of width three, two and one.
      Goal: the shape of a0 and b0 is cylindrical.
  - problem: p02
    style: one sentence per fact, the objects typed one by one
    solved: true
    text: |
      a0 is a part. b0 is a part. circular is a shape. oblong is a shape.
      blue, yellow, red and black are colours. one, two and three are widths.
      back is an orientation. front is an orientation.
      The shape of a0 is oblong. The surface condition of a0 is smooth. a0 is painted black.
      a0 has a hole of width three oriented back. The temperature of a0 is cold.
      The shape of b0 is circular. The surface condition of b0 is smooth. b0 is painted yellow.
      b0 has a hole of width three oriented back. The temperature of b0 is cold.
      The drill-press can orient back. The punch can orient back.
      The drill-press can orient front. The punch can orient front.
      The immersion-painter has yellow paint. The spray-painter has yellow paint.
      The immersion-painter has blue paint. The spray-painter has blue paint.
      The immersion-painter has black paint. The spray-painter has black paint.
      The immersion-painter has red paint. The spray-painter has red paint.
      The drill-press has a bit of width three. The punch has a bit of width three.
      The drill-press has a bit of width two. The punch has a bit of width two.
      The drill-press has a bit of width one. The punch has a bit of width one.
      In the end a0 should be painted yellow and b0 should be painted blue.
