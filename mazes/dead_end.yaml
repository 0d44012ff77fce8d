# The paper's board (120 cm x 240 cm, 30 cm roads, 15 cm walls) with one trap for the hill
# climber: at the second turn both sides are open, and the LONGER side (south, 75 cm to the
# wall) is a dead end, while the way on (north, 45 cm to the wall) is the shorter side. The
# literal hill climber turns into the dead end; escaping needs backtracking. Otherwise as
# paper.yaml: one corridor, 6 turns (R L L R R L), 345 cm from the start to the exit.
# See docs/mazes.md for the route.
name: dead_end
description: >-
  The paper's board with one T-junction whose longer side is a dead end (the hill climber's
  trap); the way on is the shorter side. 345 cm, 6 turns (R L L R R L) to an exit in the north.
cell_cm: 30
wall_thickness_cm: 1.5   # a guess, as in paper.yaml
wall_height_cm: 15
start: {heading: north}
goal: exit
map: |
  o---o---o   o---o
  |       |   |   |
  o   o---o   o   o
  |   |       |   |
  o   o   o---o   o
  |   |   |       |
  o   o   o   o   o
  |   |   |       |
  o   o   o---o   o
  |   |       |   |
  o---o---o   o   o
  |           |   |
  o   o---o   o   o
  |   |   |   |   |
  o   o   o   o   o
  | S |   |   |   |
  o---o---o---o---o
