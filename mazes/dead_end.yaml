# The paper's board (120 cm x 240 cm, 30 cm roads, 15 cm walls) and the paper's route
# (R L L R R L, 345 cm), with one dead end the paper's hill climber cannot handle: where
# the route turns east at cell (0, 2), the road straight ahead goes on north for three
# more cells and stops. Straight ahead reads longer (about 100 cm) than the way on to the
# east (about 75 cm), and a hill climber only decides at walls, so it drives past the
# junction into the dead end, where it cannot turn round cleanly: in the simulator it
# ends "failed at 3rd turn: collision" (a robot that did turn round would pass the
# junction again and shuttle between the dead end and the start: a loop).
# trees/hill_climb_backtrack.yaml turns back at the dead end and takes the side road.
name: dead_end
description: >-
  The paper's maze with one dead end: at cell (0, 2) the longer way, straight on, is a
  dead end three cells long; the way on is the side road to the east.
cell_cm: 30
wall_thickness_cm: 1.5   # a guess, as in paper.yaml
wall_height_cm: 15
start: {heading: north}
goal: exit
map: |
  o---o---o   o---o
  |   |   |   |   |
  o---o---o   o---o
  |   |       |   |
  o---o   o---o---o
  |   |   |   |   |
  o   o   o---o---o
  |   |       |   |
  o   o---o   o---o
  |   |   |   |   |
  o   o---o   o---o
  |           |   |
  o   o---o---o---o
  |   |   |   |   |
  o   o---o---o---o
  | S |   |   |   |
  o---o---o---o---o
