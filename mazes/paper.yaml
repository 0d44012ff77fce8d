# The maze of the paper: Rakhmanov et al., "Experimentation on the motion of an obstacle
# avoiding robot" (Nile University of Nigeria). A wooden board 120 cm x 240 cm with 30 cm wide
# roads (a 4 x 8 grid of 30 cm cells) and 15 cm high walls. One winding corridor, no dead ends,
# no loops: 6 turns (R L L R R L), 345 cm along the cell centres from the start to the exit.
# At every wall where the robot must turn, the way on reads longer than the closed side, so
# the paper's hill climber escapes. The cells off the route are walled off and unused.
# See docs/mazes.md for the route.
name: paper
description: >-
  The maze of Rakhmanov et al.: 120 cm x 240 cm board, 30 cm roads, 15 cm walls;
  one corridor of 345 cm with 6 turns (R L L R R L) from the start to an exit in the north wall.
cell_cm: 30
wall_thickness_cm: 1.5   # a guess: the paper gives no thickness; 15 mm plywood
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
  o   o   o---o   o
  |   |       |   |
  o   o---o   o   o
  |       |   |   |
  o---o---o   o   o
  |           |   |
  o   o---o---o   o
  |   |           |
  o   o   o   o   o
  | S |           |
  o---o---o---o---o
