# A T-junction whose longer side is a dead end. The road north from the start ends at a
# wall at cell (3, 2): to the west the road goes on three cells and stops (it reads the
# larger distance, about 100 cm); to the east it goes two cells and turns north to the
# exit (about 70 cm). A hill climber takes the longer side first, into the dead end.
# The paper's tree (trees/hill_climb.yaml) gets out anyway: at the end of the dead end it
# turns round and drives back straight across the junction into the east road. The
# cells off the road are walled off and unused, as in paper.yaml.
name: t_junction
description: >-
  A T-junction whose longer side (west, three cells) is a dead end; the way on is the
  shorter side (east, two cells), then north to an exit.
cell_cm: 30
wall_thickness_cm: 1.5
wall_height_cm: 15
start: {heading: north}
goal: exit
map: |
  o---o---o---o---o---o   o---o
  |   |   |   |   |   |   |   |
  o---o---o---o---o---o   o---o
  |                       |   |
  o---o---o---o   o---o---o---o
  |   |   |   |   |   |   |   |
  o---o---o---o   o---o---o---o
  |   |   |   | S |   |   |   |
  o---o---o---o---o---o---o---o
